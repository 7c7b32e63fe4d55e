#include "kernels/ceiling.hpp"

#include <algorithm>
#include <set>
#include <stdexcept>

#include "core/error.hpp"
#include "core/sector.hpp"

namespace airlane::kernels {

namespace {

class Constant : public Controller {
 public:
  explicit Constant(Action a) : a_(int32_t(a)) {}
  void act(const core::BatchState& b, const core::Sector&, int32_t* actions) override {
    std::fill(actions, actions + b.n_lanes(), a_);
  }

 private:
  int32_t a_;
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
  std::vector<bool> straight;
  for (const core::RouteGeom& g : sec.routes) straight.push_back(g.s0.size() == 1);
  opt.los_events = true;
  opt.flights = false;
  Constant fast(Action::kFast), slow(Action::kSlow);
  const std::vector<EpisodeRecord> ef = run_episodes(sec, fast, opt), es = run_episodes(sec, slow, opt);
  Ceiling c;
  for (std::size_t k = 0; k < ef.size(); ++k) {
    const EpisodeRecord &f = ef[k], &s = es[k];
    // the same flights in both runs: the arrivals never wait for a slot
    if (f.env != s.env || f.episode != s.episode || f.m.spawned != s.m.spawned || f.m.spawn_delayed != 0 ||
        s.m.spawn_delayed != 0) {
      throw std::logic_error("ceiling: the two runs did not fly the same arrivals");
    }
    std::set<Pair> lost_slow;
    for (const auto& v : s.los)
      if (v.uncoop_a || v.uncoop_b) lost_slow.insert(key(v));
    std::set<Pair> unavoidable;
    std::set<int32_t> ids;
    for (const auto& v : f.los) {
      const bool two = v.uncoop_a && v.uncoop_b;
      const bool one = v.uncoop_a != v.uncoop_b && straight[std::size_t(v.route_a)] && straight[std::size_t(v.route_b)];
      if (!(two || one) || !lost_slow.count(key(v)) || !unavoidable.insert(key(v)).second) continue;
      (two ? c.pairs_both : c.pairs_one)++;
      ids.insert(v.id_a);
      ids.insert(v.id_b);
    }
    ++c.episodes;
    c.flights += f.m.spawned;
    c.aircraft += int64_t(ids.size());
    c.pairs.emplace_back(unavoidable.begin(), unavoidable.end());
  }
  return c;
}

}  // namespace airlane::kernels
