// A uniform grid over one instance's aircraft (issue 31, dense sectors): a counting sort of its
// slots by cell, so that a neighbour search visits the aircraft near a point ring by ring instead
// of every slot. Internal to kernels/; its memory is the step's scratch (no allocation).
//
// The bound that lets a search stop: an aircraft in a cell more than r cells away (Chebyshev) from
// the observer's cell is more than r cells' width away. Positions outside the box are clamped into
// its edge cells, which keeps the bound: a clamped cell lies between the true position and the box.
#pragma once
#include <algorithm>
#include <bit>
#include <cmath>
#include <cstddef>
#include <cstdint>

#include "core/sector.hpp"

namespace airlane::kernels {

struct CellGrid {
  float x0 = 0, y0 = 0, cell = 1, inv_cell = 1;
  int nx = 1, ny = 1;
  int32_t* start = nullptr;    // (nx * ny + 1): cell c holds items[start[c], start[c + 1])
  int32_t* items = nullptr;    // slots by cell, ascending within a cell
  int32_t* cell_of = nullptr;  // (n_slot) the build's scratch
  // each item's position and one more field (e.g. its place along its route), copied in item order
  // so that a search reads them in sequence (float bits in the int32 scratch)
  int32_t* fields = nullptr;  // (3 x n_slot)
  int n_items = 0;
  float x(int k) const { return std::bit_cast<float>(fields[3 * k]); }
  float y(int k) const { return std::bit_cast<float>(fields[3 * k + 1]); }
  float aux(int k) const { return std::bit_cast<float>(fields[3 * k + 2]); }

  // the sector's grid, its cells merged `merge` x `merge` (a coarser grid for a longer reach), in
  // memory of sec.grid_memory() int32s
  static CellGrid of(const core::Sector& sec, int merge, int32_t* memory) {
    CellGrid g;
    g.x0 = float(sec.grid_x0_nm);
    g.y0 = float(sec.grid_y0_nm);
    g.cell = float(sec.grid_cell_nm * merge);
    g.inv_cell = 1.0f / g.cell;
    g.nx = (sec.grid_nx + merge - 1) / merge;
    g.ny = (sec.grid_ny + merge - 1) / merge;
    g.start = memory;
    g.items = memory + g.nx * g.ny + 1;
    g.cell_of = g.items + sec.n_slot;
    g.fields = g.cell_of + sec.n_slot;
    return g;
  }

  int col(float x) const { return std::clamp(int(std::floor((x - x0) * inv_cell)), 0, nx - 1); }
  int row(float y) const { return std::clamp(int(std::floor((y - y0) * inv_cell)), 0, ny - 1); }
  // a distance every aircraft outside the rings 0..r around a point lies beyond (the cells' width
  // less 1e-3 nm, more than a float position's rounding anywhere in a sector)
  float beyond(int r) const { return std::max(0.0f, float(r) * cell - 1e-3f); }

  // fills the grid with the slots s < n_slot for which keep(s), at (px[s * stride], py[s * stride]),
  // with pa[s * stride] as each one's aux() (pa may be px)
  template <class Keep>
  void build(int n_slot, const float* px, const float* py, const float* pa, std::size_t stride, Keep&& keep) {
    const int n_cell = nx * ny;
    std::fill(start, start + n_cell + 1, 0);
    for (int s = 0; s < n_slot; ++s) {
      int c = -1;
      if (keep(s)) {
        c = row(py[std::size_t(s) * stride]) * nx + col(px[std::size_t(s) * stride]);
        ++start[c + 1];
      }
      cell_of[s] = c;
    }
    for (int c = 0; c < n_cell; ++c) start[c + 1] += start[c];
    // place in slot order (start[c] runs ahead as cell c fills, then is shifted back)
    for (int s = 0; s < n_slot; ++s)
      if (cell_of[s] >= 0) items[start[cell_of[s]]++] = s;
    for (int c = n_cell; c > 0; --c) start[c] = start[c - 1];
    start[0] = 0;
    n_items = start[n_cell];
    for (int k = 0; k < n_items; ++k) {
      const std::size_t i = std::size_t(items[k]) * stride;
      fields[3 * k] = std::bit_cast<int32_t>(px[i]);
      fields[3 * k + 1] = std::bit_cast<int32_t>(py[i]);
      fields[3 * k + 2] = std::bit_cast<int32_t>(pa[i]);
    }
  }

  // calls f(k) for every item k (slot items[k]) in the cells at Chebyshev distance r from cell
  // (cx, cy); false when no such cell lies inside the grid (every ring from r on is empty: the
  // search is over)
  template <class F>
  bool ring(int cx, int cy, int r, F&& f) const {
    if (r > std::max(std::max(cx, nx - 1 - cx), std::max(cy, ny - 1 - cy))) return false;
    auto visit = [&](int x, int y) {
      const int c = y * nx + x;
      for (int k = start[c]; k < start[c + 1]; ++k) f(k);
    };
    const int xa = std::max(cx - r, 0), xb = std::min(cx + r, nx - 1);
    if (r == 0) {
      visit(cx, cy);
      return true;
    }
    if (cy - r >= 0)
      for (int x = xa; x <= xb; ++x) visit(x, cy - r);
    if (cy + r < ny)
      for (int x = xa; x <= xb; ++x) visit(x, cy + r);
    const int ya = std::max(cy - r + 1, 0), yb = std::min(cy + r - 1, ny - 1);
    if (cx - r >= 0)
      for (int y = ya; y <= yb; ++y) visit(cx - r, y);
    if (cx + r < nx)
      for (int y = ya; y <= yb; ++y) visit(cx + r, y);
    return true;
  }
};

}  // namespace airlane::kernels
