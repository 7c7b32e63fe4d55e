// The resolution ceiling (kernels/ceiling.hpp): on a hand-made crossing it counts exactly the pairs
// no speed profile can save (two uncooperative aircraft; one uncooperative aircraft, or two
// cooperative ones, met where neither extreme gets clear), none where a cooperative one can, and
// controllers flown in the realistic world lose every pair it calls unavoidable.
#include <doctest/doctest.h>

#include <set>

#include "core/error.hpp"
#include "kernels/ceiling.hpp"
#include "tests/helpers.hpp"

using namespace airlane;

namespace {

// two perpendicular routes that start d nm before their crossing; one aircraft each at t = 0, both
// at the same speed, so at a constant speed they meet at the crossing; half the aircraft uncooperative
core::Scenario crossing(double d) {
  core::Scenario sc = test::make_scenario({{{-d, 0}, {d, 0}}, {{0, -d}, {0, d}}});
  sc.uncertainty.uncooperative = {0.5, 0.5};
  return sc;
}

// per episode, how many of the pair are uncooperative: read off the LOS they have flying straight on
std::vector<int> uncooperative_per_episode(const core::Scenario& sc, const kernels::RunOptions& ro) {
  core::Sector sec = core::build_sector(sc);
  kernels::BaselineController hold(kernels::Baseline::kHold);
  kernels::RunOptions o = ro;
  o.los_events = true;
  std::vector<int> n;
  for (const auto& ep : kernels::run_episodes(sec, hold, o)) {
    REQUIRE(ep.los.size() == 1);
    n.push_back(int(ep.los[0].uncoop_a) + int(ep.los[0].uncoop_b));
  }
  return n;
}

}  // namespace

TEST_CASE(
    "ceiling: a pair that meets at spawn is unavoidable with one uncooperative aircraft; with a long approach only "
    "with two") {
  kernels::RunOptions ro;
  ro.envs = 64;
  ro.episodes = 1;
  ro.seed = 3;
  ro.threads = 1;
  for (double d : {2.1, 40.0}) {
    CAPTURE(d);
    const core::Scenario sc = crossing(d);
    std::vector<int> n = uncooperative_per_episode(sc, ro);
    int64_t none = 0, one = 0, two = 0;
    for (int k : n) {
      none += k == 0;
      one += k == 1;
      two += k == 2;
    }
    REQUIRE(one > 5);  // p = 0.5: about 32 and 16 of 64
    REQUIRE(two > 5);
    const kernels::Ceiling c = kernels::resolution_ceiling(sc, ro);
    CHECK(c.episodes == 64);
    CHECK(c.flights == 128);
    CHECK(c.pairs_both == two);
    // 2.97 nm apart at spawn and closing: lost whatever either does; 40 nm out a cooperative one
    // gets clear by slowing down (or speeding up), and of two cooperative ones either can
    CHECK(c.pairs_one == (d < 3 ? one : 0));
    CHECK(c.pairs_coop == (d < 3 ? none : 0));
    CHECK(c.aircraft == 2 * (c.pairs_both + c.pairs_one + c.pairs_coop));
    CHECK(c.resolution() == doctest::Approx(1.0 - double(c.aircraft) / 128.0));
    for (std::size_t k = 0; k < n.size(); ++k) {
      const bool lost = n[k] == 2 || d < 3;
      CHECK(c.pairs[k].size() == std::size_t(lost));
      if (lost) CHECK(c.pairs[k][0] == std::pair<int32_t, int32_t>(0, 1));
    }
  }
  // nobody uncooperative: 40 nm out nothing is claimed, 2.97 nm apart at spawn every pair
  for (double d : {2.1, 40.0}) {
    CAPTURE(d);
    core::Scenario sc = crossing(d);
    sc.uncertainty.uncooperative = {};
    const kernels::Ceiling c = kernels::resolution_ceiling(sc, ro);
    CHECK(c.pairs_both + c.pairs_one == 0);
    CHECK(c.pairs_coop == (d < 3 ? 64 : 0));
    CHECK(c.resolution() == (d < 3 ? 0.0 : 1.0));
  }
}

TEST_CASE("ceiling: controllers flown in the realistic world lose every pair it calls unavoidable") {
  const core::Scenario world = core::patch_uncertainty(core::load_scenario("case1-dense"), "realistic", "test");
  kernels::RunOptions ro;
  ro.envs = 48;
  ro.episodes = 1;
  ro.seed = 7;
  ro.threads = 1;
  const kernels::Ceiling c = kernels::resolution_ceiling(world, ro);
  REQUIRE(c.pairs_both + c.pairs_one + c.pairs_coop > 0);
  core::Sector sec = core::build_sector(world);
  for (auto which : {kernels::Baseline::kRule, kernels::Baseline::kRandom, kernels::Baseline::kHold}) {
    kernels::BaselineController ctl(which);
    kernels::RunOptions o = ro;
    o.los_events = true;
    const auto eps = kernels::run_episodes(sec, ctl, o);
    REQUIRE(eps.size() == c.pairs.size());
    int64_t lost = 0;
    for (std::size_t k = 0; k < eps.size(); ++k) {
      std::set<std::pair<int32_t, int32_t>> got;
      for (const auto& v : eps[k].los) got.insert(std::minmax(v.id_a, v.id_b));
      std::set<int32_t> ids;
      for (const auto& p : c.pairs[k]) {
        lost += int64_t(got.count(p));
        ids.insert({p.first, p.second});
      }
      CHECK(eps[k].m.spawned - eps[k].m.goals >= int32_t(ids.size()));  // never more resolved than the ceiling
    }
    CHECK(lost == c.pairs_both + c.pairs_one + c.pairs_coop);
  }
}

TEST_CASE("ceiling: a pair is claimed only where both extremes enter LOS on the same legs; the log has the legs") {
  kernels::RunOptions ro;
  ro.envs = 64;
  ro.episodes = 1;
  ro.seed = 3;
  ro.threads = 1;
  // a bend after the crossing: the LOS at spawn is on the first legs in every run, so claimed
  core::Scenario sc = crossing(2.1);
  sc.routes[0].waypoints = {{-2.1, 0}, {2.1, 0}, {10, 5}};
  int64_t one = 0, two = 0;
  for (int k : uncooperative_per_episode(sc, ro)) {
    one += k == 1;
    two += k == 2;
  }
  REQUIRE(two > 5);
  const kernels::Ceiling c = kernels::resolution_ceiling(sc, ro);
  CHECK(c.pairs_both == two);
  CHECK(c.pairs_one == one);
  // a bend 10 nm before the crossing, both 20 nm out: at one speed they meet on route 0's second leg
  core::Scenario bent = test::make_scenario({{{-20, 1}, {-10, 0}, {10, 0}}, {{0, -20}, {0, 20}}});
  core::Sector sec = core::build_sector(bent);
  kernels::BaselineController hold(kernels::Baseline::kHold);
  kernels::RunOptions o = ro;
  o.envs = 4;
  o.los_events = true;
  for (const auto& ep : kernels::run_episodes(sec, hold, o)) {
    REQUIRE(ep.los.size() == 1);
    CHECK(ep.los[0].route_a == 0);
    CHECK(ep.los[0].leg_a == 1);
    CHECK(ep.los[0].leg_b == 0);
  }
  sc.on_conflict = core::OnConflict::kRemove;  // flights that end at a LOS: refused
  CHECK_THROWS_WITH_AS(kernels::resolution_ceiling(sc, ro), doctest::Contains("on_conflict"), core::InputError);
}
