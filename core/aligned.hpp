// 64-byte aligned, fixed-size arrays: allocated once, never resized in a hot loop. An array either
// owns its memory or is placed in memory another owns (an arena: core/batch.cpp's BatchState).
#pragma once
#include <algorithm>
#include <cstddef>
#include <cstdlib>
#include <cstring>
#include <memory>
#include <new>

#include <sys/mman.h>
#include <utility>

namespace airlane::core {

// bytes rounded up to whole 64-byte cache lines (at least one line)
inline std::size_t line_bytes(std::size_t bytes) { return (std::max<std::size_t>(bytes, 1) + 63) / 64 * 64; }

// at least `bytes` of 64-byte aligned memory, for std::free; from 2 MiB on, on 2 MiB boundaries with
// transparent huge pages: the SoA rows are far apart, and 4 KiB pages would cost a TLB miss per row
inline void* alloc_lines(std::size_t bytes) {
  constexpr std::size_t kHuge = std::size_t(2) << 20;
  bytes = line_bytes(bytes);
  const std::size_t align = bytes >= kHuge ? kHuge : 64;
  bytes = (bytes + align - 1) / align * align;
  void* p = std::aligned_alloc(align, bytes);
  if (!p) throw std::bad_alloc();
  if (align == kHuge) ::madvise(p, bytes, MADV_HUGEPAGE);
  return p;
}

template <class T>
class AlignedVec {
 public:
  AlignedVec() = default;
  explicit AlignedVec(std::size_t n, T fill = T()) { assign(n, fill); }
  AlignedVec(const AlignedVec& o) { *this = o; }
  AlignedVec(AlignedVec&& o) noexcept { swap(o); }
  AlignedVec& operator=(const AlignedVec& o) {
    if (this != &o) {
      allocate(o.size_);
      if (o.size_) std::memcpy(data_, o.data_, o.size_ * sizeof(T));
    }
    return *this;
  }
  AlignedVec& operator=(AlignedVec&& o) noexcept {
    swap(o);
    return *this;
  }
  ~AlignedVec() { release(); }

  // size in elements; the byte size is rounded up to whole cache lines
  void assign(std::size_t n, T fill) {
    allocate(n);
    for (std::size_t i = 0; i < n; ++i) data_[i] = fill;
  }
  // n elements at p (64-byte aligned, owned by the caller, which keeps it alive), set to fill
  void place(T* p, std::size_t n, T fill) {
    release();
    data_ = n ? p : nullptr;
    size_ = n;
    owned_ = false;
    for (std::size_t i = 0; i < n; ++i) data_[i] = fill;
  }
  void fill(T v) {
    for (std::size_t i = 0; i < size_; ++i) data_[i] = v;
  }
  T* data() { return data_; }
  const T* data() const { return data_; }
  std::size_t size() const { return size_; }
  T& operator[](std::size_t i) { return data_[i]; }
  const T& operator[](std::size_t i) const { return data_[i]; }
  void swap(AlignedVec& o) noexcept {
    std::swap(data_, o.data_);
    std::swap(size_, o.size_);
    std::swap(owned_, o.owned_);
  }

 private:
  void release() {
    if (owned_) std::free(data_);
    data_ = nullptr;
    size_ = 0;
    owned_ = true;
  }
  void allocate(std::size_t n) {
    release();
    size_ = n;
    if (n == 0) return;
    data_ = static_cast<T*>(alloc_lines(n * sizeof(T)));
  }
  T* data_ = nullptr;
  std::size_t size_ = 0;
  bool owned_ = true;
};

// one block of alloc_lines memory that arrays are placed in (AlignedVec::place), freed when the last
// copy of the pointer goes
inline std::shared_ptr<unsigned char> arena(std::size_t bytes) {
  return std::shared_ptr<unsigned char>(static_cast<unsigned char*>(alloc_lines(bytes)),
                                        [](unsigned char* p) { std::free(p); });
}

}  // namespace airlane::core
