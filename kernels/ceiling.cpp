#include "kernels/ceiling.hpp"

#include <algorithm>
#include <array>
#include <map>
#include <set>
#include <stdexcept>

#include "core/error.hpp"
#include "core/sector.hpp"

namespace airlane::kernels {

namespace {

// every cooperative aircraft at maximum or minimum cruise: all fast, all slow, or by bit `bit` of
// its id (set: fast; `invert` swaps)
class Extreme : public Controller {
 public:
  Extreme(int bit, bool invert) : bit_(bit), invert_(invert) {}
  void act(const core::BatchState& b, const core::Sector&, int32_t* actions) override {
    for (std::size_t i = 0; i < b.n_lanes(); ++i) {
      const bool fast = (bit_ < 0 || ((b.ac_id[i] >> bit_) & 1) != 0) != invert_;
      actions[i] = int32_t(fast ? Action::kFast : Action::kSlow);
    }
  }

 private:
  int bit_;
  bool invert_;
};

using Pair = std::pair<int32_t, int32_t>;

Pair key(const core::LosEvent& v) { return std::minmax(v.id_a, v.id_b); }

}  // namespace

Ceiling resolution_ceiling(const core::Scenario& world, RunOptions opt) {
  // a removal would end flights early, differently under each controller
  if (world.on_conflict == core::OnConflict::kRemove)
    throw core::InputError("ceiling: " + world.name + " has on_conflict \"remove\"; the bound needs \"continue\"");
  core::Scenario sc = world;
  sc.uncertainty.ignore = {};
  sc.uncertainty.response_lo_s = sc.uncertainty.response_hi_s = 0;
  // room for every route's aircraft at minimum cruise into the strongest headwind, so that no
  // arrival waits for a slot (the flights do not depend on the layout: ideal pilots draw nothing
  // per slot, and nothing here is observed)
  const core::Sector sec = core::build_sector(sc, sc.uncertainty.wind_max_kt.hi);
  opt.los_events = true;
  opt.flights = false;
  Extreme fast(-1, false), slow(-1, true);
  const std::vector<EpisodeRecord> ef = run_episodes(sec, fast, opt), es = run_episodes(sec, slow, opt);
  int32_t most = 1;
  for (const EpisodeRecord& r : ef) most = std::max(most, r.m.spawned);
  int bits = 0;
  while ((int64_t(1) << bits) < most) ++bits;
  // by_bit[k][0]: bit k set fast, by_bit[k][1]: the reverse
  std::vector<std::array<std::vector<EpisodeRecord>, 2>> by_bit(static_cast<std::size_t>(bits));
  for (int k = 0; k < bits; ++k) {
    Extreme a(k, false), r(k, true);
    by_bit[std::size_t(k)] = {run_episodes(sec, a, opt), run_episodes(sec, r, opt)};
  }
  // a pair's first entry into LOS in a run: the legs each was on
  using Legs = std::pair<int32_t, int32_t>;
  auto entries = [](const EpisodeRecord& r) {
    std::map<Pair, Legs> m;
    for (const auto& v : r.los) {
      const bool swap = v.id_a > v.id_b;
      m.emplace(key(v), swap ? Legs{v.leg_b, v.leg_a} : Legs{v.leg_a, v.leg_b});
    }
    return m;
  };
  Ceiling c;
  for (std::size_t k = 0; k < ef.size(); ++k) {
    const EpisodeRecord &f = ef[k], &s = es[k];
    // the same flights in every run: the arrivals never wait for a slot
    auto same = [&](const EpisodeRecord& r) {
      return r.env == f.env && r.episode == f.episode && r.m.spawned == f.m.spawned && r.m.spawn_delayed == 0;
    };
    bool ok = same(s) && f.m.spawn_delayed == 0;
    for (const auto& runs : by_bit) ok = ok && same(runs[0][k]) && same(runs[1][k]);
    if (!ok) throw std::logic_error("ceiling: the runs did not fly the same arrivals");
    const auto in_fast = entries(f), in_slow = entries(s);
    std::set<Pair> unavoidable;
    std::set<int32_t> ids;
    auto claim = [&](const core::LosEvent& v, int64_t& kind) {
      if (!unavoidable.insert(key(v)).second) return;
      kind++;
      ids.insert(v.id_a);
      ids.insert(v.id_b);
    };
    for (const auto& v : f.los) {
      if (v.uncoop_a && v.uncoop_b) {
        claim(v, c.pairs_both);
      } else if (v.uncoop_a != v.uncoop_b) {
        auto it = in_slow.find(key(v));
        if (it != in_slow.end() && it->second == in_fast.at(key(v))) claim(v, c.pairs_one);
      }
    }
    // two cooperative aircraft: the lowest bit where their ids differ puts them at opposite
    // extremes, one way in by_bit[bit][0] and the other in by_bit[bit][1]
    if (bits > 0) {
      std::vector<std::array<std::map<Pair, Legs>, 2>> in_bit(static_cast<std::size_t>(bits));
      for (int b = 0; b < bits; ++b)
        for (int side = 0; side < 2; ++side)
          in_bit[std::size_t(b)][std::size_t(side)] = entries(by_bit[std::size_t(b)][std::size_t(side)][k]);
      for (int b = 0; b < bits; ++b) {
        for (const auto& v : by_bit[std::size_t(b)][0][k].los) {
          if (v.uncoop_a || v.uncoop_b) continue;
          const Pair p = key(v);
          if (__builtin_ctz(uint32_t(p.first ^ p.second)) != b) continue;
          const auto& other = in_bit[std::size_t(b)][1];
          auto it = other.find(p);
          if (it != other.end() && it->second == in_bit[std::size_t(b)][0].at(p)) claim(v, c.pairs_coop);
        }
      }
    }
    ++c.episodes;
    c.flights += f.m.spawned;
    c.aircraft += int64_t(ids.size());
    c.pairs.emplace_back(unavoidable.begin(), unavoidable.end());
  }
  return c;
}

}  // namespace airlane::kernels
