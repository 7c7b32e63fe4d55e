// The safety watch (airlane safety) and the shield: a scripted near miss is counted once as LOS
// and once as NMAC with its closest approach; an instance replayed alone (its key, first_env)
// reproduces the encounter a large batch recorded; the shield replaces an unsafe advisory and
// leaves a safe one; the watch never changes the flight and scalar == SIMD with it on.
#include <doctest/doctest.h>
#include <omp.h>

#include <cmath>
#include <optional>

#include "kernels/control.hpp"
#include "kernels/runner.hpp"
#include "tests/helpers.hpp"

using namespace airlane;

namespace {

// two routes crossing at right angles at (0, 0), 50 nm from each start: equal speeds meet there
core::Scenario crossing_scenario() { return test::make_scenario({{{-50, 0}, {50, 0}}, {{0, -50}, {0, 50}}}, 2); }

core::Sector crossing(double watch_nm, double nmac_nm) {
  core::Sector sec = core::build_sector(crossing_scenario());
  sec.watch_nm = watch_nm;
  sec.nmac_nm = nmac_nm;
  return sec;
}

// hold actions until instance 0 ends its first episode
void fly_episode(core::BatchState& b, const core::Sector& sec, kernels::Impl impl = kernels::Impl::kSimd) {
  for (int t = 0; t < 1000 && b.episode[0] == 0; ++t) test::step_all(b, sec, int(kernels::Action::kHold), impl);
  REQUIRE(b.episode[0] == 1);
}

}  // namespace

TEST_CASE("safety watch: a scripted near miss is one LOS pair and one NMAC, its closest approach recorded") {
  core::Sector sec = crossing(5, 1);
  core::BatchState b;
  kernels::init_batch(b, sec, 1, 1);
  fly_episode(b, sec);
  CHECK(b.finished[0].los_pairs == 1);
  CHECK(b.nmac_fin[0] == 1);
  // sampled every 1 s sub-step at 404.5 kt each: the two are at most 0.08 nm off the point together
  const double d = std::sqrt(double(b.worst_fin_d2[0]));
  CHECK(d < 0.16);
  CHECK(b.worst_fin_t[0] == doctest::Approx(50.0 / 404.53 * 3600).epsilon(0.01));
  CHECK(b.worst_fin_a[0] == 0);
  CHECK(b.worst_fin_b[0] == 1);
  int pairs = 0;
  for (int k = 0; k < core::kWatchBins; ++k) pairs += b.watch_hist_fin[std::size_t(k) * b.n_env_pad];
  CHECK(pairs == 1);
  CHECK(b.watch_hist_fin[0] == 1);  // the first bin: 0 to 0.1 nm
  CHECK(b.flight_s_fin[0] == doctest::Approx(2 * 100.0 / 404.53 * 3600).epsilon(0.01));
  // an NMAC distance below that closest approach counts none; the LOS stays
  core::Sector strict = crossing(5, d * 0.5);
  core::BatchState c;
  kernels::init_batch(c, strict, 1, 1);
  fly_episode(c, strict);
  CHECK(c.finished[0].los_pairs == 1);
  CHECK(c.nmac_fin[0] == 0);
}

TEST_CASE("safety watch: the flight is the same with it on, and scalar == simd") {
  core::Scenario s = core::load_scenario("case1-dense");
  core::Sector plain = core::build_sector(s), watched = plain;
  watched.watch_nm = 5;
  watched.nmac_nm = 1;
  core::BatchState a, b, c;
  kernels::init_batch(a, plain, 24, 3);
  kernels::init_batch(b, watched, 24, 3);
  kernels::init_batch(c, watched, 24, 3);
  core::AlignedVec<int32_t> act(a.n_lanes(), 1);
  int nmac = 0;
  for (int t = 0; t < 400; ++t) {
    kernels::random_actions(a, plain, act.data());
    kernels::step(a, plain, act.data(), kernels::Impl::kSimd, 1);
    kernels::step(b, watched, act.data(), kernels::Impl::kSimd, 1);
    kernels::step(c, watched, act.data(), kernels::Impl::kScalar, 1);
    REQUIRE(core::first_difference(b, c) == "");
    for (std::size_t i = 0; i < a.n_lanes(); ++i) {
      REQUIRE(a.x[i] == b.x[i]);
      REQUIRE(a.reward[i] == b.reward[i]);
    }
    for (int e = 0; e < 24; ++e) {
      if (!b.episode_done[e]) continue;
      nmac += b.nmac_fin[e];
      CHECK(b.nmac_fin[e] <= b.finished[e].los_pairs);  // every NMAC pair was in LOS
    }
  }
  CHECK(nmac > 0);  // random actions on the dense sector: the NMAC path ran
}

TEST_CASE("safety watch: an instance replayed alone reproduces the encounter the batch recorded") {
  core::Sector sec = core::build_sector(core::load_scenario("case1-dense"));
  sec.watch_nm = 5;
  sec.nmac_nm = 1;
  core::BatchState big;
  kernels::init_batch(big, sec, 40, 2024);
  std::vector<float> worst(40, -1.0f);
  std::vector<int> a_id(40, -1);
  core::AlignedVec<int32_t> act(big.n_lanes(), int32_t(kernels::Action::kHold));
  for (int t = 0; t < 1000; ++t) {
    kernels::step(big, sec, act.data(), kernels::Impl::kSimd, 2);
    for (int e = 0; e < 40; ++e) {
      if (big.episode_done[e] && big.episode[e] == 2) {  // the instance's episode 1
        worst[e] = big.worst_fin_d2[e];
        a_id[e] = big.worst_fin_a[e];
      }
    }
  }
  for (int inst : {7, 31}) {
    REQUIRE(worst[inst] >= 0);
    core::BatchState one;  // what `airlane render --instance I --episode 1` flies
    kernels::init_batch(one, sec, 1, 2024, inst);
    core::AlignedVec<int32_t> a1(one.n_lanes(), int32_t(kernels::Action::kHold));
    for (int t = 0; t < 1000 && one.episode[0] < 2; ++t) kernels::step(one, sec, a1.data(), kernels::Impl::kScalar, 1);
    CHECK(one.worst_fin_d2[0] == worst[inst]);
    CHECK(one.worst_fin_a[0] == a_id[inst]);
  }
}

TEST_CASE("shields: an advisory into a predicted conflict is replaced, a safe one is left") {
  for (kernels::Shield shield : {kernels::Shield::kRule, kernels::Shield::kCpa}) {
    CAPTURE(kernels::shield_name(shield));
    core::Sector sec = crossing(0, 0);
    core::BatchState b;
    kernels::init_batch(b, sec, 1, 1);
    const int sa = sec.routes[0].first_slot, sb = sec.routes[1].first_slot;
    REQUIRE(sa < sb);  // the cpa shield judges A first
    // B 10 nm before the crossing, A 11 nm before it at the same speed, both speeding up: A is
    // second there and the two would pass 0.7 nm apart, so A must yield (rule) / A's safest action
    // is to slow down (cpa); B goes first, and against A slowing its speed-up is safe
    test::place(b, sec, sb, 0, 40, 404.53);
    test::place(b, sec, sa, 0, 39, 404.53);
    core::AlignedVec<int32_t> act(b.n_lanes(), int32_t(kernels::Action::kFast));
    CHECK(kernels::shield_actions(shield, b, sec, act.data()) == 1);
    CHECK(act[b.slot_index(sa, 0)] == int32_t(kernels::Action::kSlow));
    CHECK(act[b.slot_index(sb, 0)] == int32_t(kernels::Action::kFast));
    // already slowing, the safest: nothing to replace
    CHECK(kernels::shield_actions(shield, b, sec, act.data()) == 0);
    // A 40 nm from the crossing (at most 33 nm closer after 240 s, B long gone): every advisory stays
    test::place(b, sec, sa, 0, 10, 404.53);
    core::AlignedVec<int32_t> act2(b.n_lanes(), int32_t(kernels::Action::kFast));
    CHECK(kernels::shield_actions(shield, b, sec, act2.data()) == 0);
    CHECK(act2[b.slot_index(sa, 0)] == int32_t(kernels::Action::kFast));
    if (shield != kernels::Shield::kCpa) continue;
    // a shorter look-ahead than the conflict is away sees nothing either: B and A 10 and 11 nm out
    // meet after ~90 s
    test::place(b, sec, sa, 0, 39, 404.53);
    kernels::CpaParams short_look;
    short_look.horizon_s = 30;
    CHECK(kernels::cpa_shield_actions(b, sec, act2.data(), short_look) == 0);
  }
}

TEST_CASE(
    "the rule and its shield give way where pilots may not follow: right of way speeds up while the other has not "
    "slowed") {
  // A 10 nm before the crossing, B 11 nm before it at the same speed: B must yield (slow down)
  for (bool non_compliance : {false, true}) {
    CAPTURE(non_compliance);
    core::Scenario sc = crossing_scenario();
    if (non_compliance) sc.uncertainty.uncooperative = {0.05, 0.05};
    core::Sector sec = core::build_sector(sc);
    core::BatchState b;
    kernels::init_batch(b, sec, 1, 1);
    const int sa = sec.routes[0].first_slot, sb = sec.routes[1].first_slot;
    const double nominal = double(b.tas_init[b.slot_index(sa, 0)]);
    test::place(b, sec, sa, 0, 40, nominal);
    test::place(b, sec, sb, 0, 39, nominal);
    core::AlignedVec<int32_t> act(b.n_lanes(), -1);
    kernels::baseline_actions(b, sec, kernels::Baseline::kRule, act.data());
    CHECK(act[b.slot_index(sb, 0)] == int32_t(kernels::Action::kSlow));
    // A at its initial speed holds it in a world where every advisory is followed; where some
    // pilots do not, B has not slowed yet, so A speeds up
    CHECK(act[b.slot_index(sa, 0)] == int32_t(non_compliance ? kernels::Action::kFast : kernels::Action::kHold));
    // the rule's shield gives the same advisories: a policy holding both is replaced for B (slow)
    // and, where pilots may not follow, for A (speed up); A's speed-up is left as it is
    core::AlignedVec<int32_t> pol(b.n_lanes(), int32_t(kernels::Action::kHold));
    CHECK(kernels::shield_actions(b, sec, pol.data()) == (non_compliance ? 2 : 1));
    CHECK(pol[b.slot_index(sb, 0)] == int32_t(kernels::Action::kSlow));
    CHECK(pol[b.slot_index(sa, 0)] == act[b.slot_index(sa, 0)]);
    pol[b.slot_index(sa, 0)] = int32_t(kernels::Action::kFast);
    CHECK(kernels::shield_actions(b, sec, pol.data()) == 0);
    // B down to its minimum speed (and 0.1 nm from A's distance out, still in conflict) is complying: A holds again
    test::place(b, sec, sb, 0, 39.9, sec.tas_min_kt);
    kernels::baseline_actions(b, sec, kernels::Baseline::kRule, act.data());
    CHECK(act[b.slot_index(sb, 0)] == int32_t(kernels::Action::kSlow));  // still in conflict
    CHECK(act[b.slot_index(sa, 0)] == int32_t(kernels::Action::kHold));
    pol.assign(b.n_lanes(), int32_t(kernels::Action::kHold));  // the shield: B slowed, A left holding
    CHECK(kernels::shield_actions(b, sec, pol.data()) == 1);
    CHECK(pol[b.slot_index(sa, 0)] == int32_t(kernels::Action::kHold));
  }
}

TEST_CASE(
    "cpa shield: in trail the follower closing on a holding leader is slowed; against a leader told to speed away it "
    "is left") {
  // one straight route, two aircraft 60 s apart; the follower placed in the lower slot, so the
  // shield judges it first
  core::Sector sec = core::build_sector(test::make_scenario({{{-100, 0}, {100, 0}}}, 2, 60));
  core::BatchState b;
  kernels::init_batch(b, sec, 1, 1);
  const int follow = sec.routes[0].first_slot, lead = follow + 1;
  for (int t = 0; t < 20 && b.active[b.slot_index(lead, 0)] == 0.0f; ++t)
    test::step_all(b, sec, int(kernels::Action::kHold));
  REQUIRE(b.active[b.slot_index(lead, 0)] == 1.0f);
  // 7 nm apart, the follower 60 kt faster and speeding up: 4 nm closer after 240 s behind a
  // leader holding its speed, below the 4 nm needed
  test::place(b, sec, lead, 0, 60, 380);
  test::place(b, sec, follow, 0, 53, 440);
  core::AlignedVec<int32_t> act(b.n_lanes(), int32_t(kernels::Action::kFast));
  act[b.slot_index(lead, 0)] = int32_t(kernels::Action::kHold);
  CHECK(kernels::cpa_shield_actions(b, sec, act.data()) == 1);
  CHECK(act[b.slot_index(follow, 0)] == int32_t(kernels::Action::kSlow));
  CHECK(act[b.slot_index(lead, 0)] == int32_t(kernels::Action::kHold));
  // the leader told to speed up too: it pulls away (every advisory is followed here), both stay
  core::AlignedVec<int32_t> act2(b.n_lanes(), int32_t(kernels::Action::kFast));
  CHECK(kernels::cpa_shield_actions(b, sec, act2.data()) == 0);
  // 12 nm apart behind the holding leader the same closure leaves 8 nm: safe, left alone
  test::place(b, sec, follow, 0, 48, 440);
  act2[b.slot_index(lead, 0)] = int32_t(kernels::Action::kHold);
  CHECK(kernels::cpa_shield_actions(b, sec, act2.data()) == 0);
}

namespace {
struct AllFast : kernels::Controller {
  void act(const core::BatchState& b, const core::Sector&, int32_t* actions) override {
    for (std::size_t i = 0; i < b.n_lanes(); ++i) actions[i] = int32_t(kernels::Action::kFast);
  }
};
}  // namespace

TEST_CASE("shields: deterministic, scalar == simd behind either, and the cpa shield cuts the losses it sees") {
  core::Sector sec = core::build_sector(core::load_scenario("case1-dense"));
  kernels::RunOptions ro;
  ro.envs = 16, ro.episodes = 1, ro.seed = 5, ro.threads = 1;
  auto fly = [&](std::optional<kernels::Shield> sh, kernels::Impl impl, int64_t* replaced) {
    std::unique_ptr<kernels::Controller> c = std::make_unique<AllFast>();
    if (sh) c = std::make_unique<kernels::ShieldedController>(std::move(c), *sh);
    ro.impl = impl;
    auto rec = kernels::run_episodes(sec, *c, ro);
    if (sh) *replaced = static_cast<kernels::ShieldedController&>(*c).interventions();
    int los = 0;
    for (const auto& r : rec) los += r.m.los_pairs;
    return los;
  };
  int64_t r1 = 0, r2 = 0, r3 = 0;
  const int plain = fly(std::nullopt, kernels::Impl::kSimd, nullptr);
  const int cpa = fly(kernels::Shield::kCpa, kernels::Impl::kSimd, &r1);
  CHECK(fly(kernels::Shield::kCpa, kernels::Impl::kScalar, &r2) == cpa);
  CHECK(r1 == r2);
  CHECK(r1 > 0);
  CHECK(fly(kernels::Shield::kCpa, kernels::Impl::kSimd, &r3) == cpa);
  CHECK(r3 == r1);
  CHECK(cpa < plain);  // everyone at full speed loses pairs; the shield slows the followers
  int64_t q1 = 0, q2 = 0;
  CHECK(fly(kernels::Shield::kRule, kernels::Impl::kSimd, &q1) ==
        fly(kernels::Shield::kRule, kernels::Impl::kScalar, &q2));
  CHECK(q1 == q2);
  CHECK_THROWS_WITH_AS(kernels::parse_shield("tcas", "--shield"),
                       "--shield: unknown shield \"tcas\" (expected rule or cpa)", core::InputError);
}

TEST_CASE("the rule and the shields spread instances over threads: the same actions on one thread and on two") {
  core::Sector sec = core::build_sector(core::load_scenario("case1-dense"));
  core::BatchState b;
  kernels::init_batch(b, sec, 64, 9);
  std::vector<int32_t> act(b.n_lanes());
  for (int t = 0; t < 60; ++t) {
    kernels::random_actions(b, sec, act.data());
    kernels::step(b, sec, act.data(), kernels::Impl::kSimd, 1);
  }
  // random advisories, then what each one does to them
  auto on = [&](int threads, int which) {
    omp_set_num_threads(threads);
    std::vector<int32_t> a(b.n_lanes());
    kernels::random_actions(b, sec, a.data());
    int replaced = 0;
    if (which == 0) kernels::baseline_actions(b, sec, kernels::Baseline::kRule, a.data());
    if (which == 1) replaced = kernels::shield_actions(kernels::Shield::kRule, b, sec, a.data());
    if (which == 2) replaced = kernels::shield_actions(kernels::Shield::kCpa, b, sec, a.data());
    return std::make_pair(a, replaced);
  };
  const int saved = omp_get_max_threads();
  for (int which = 0; which < 3; ++which) {
    CAPTURE(which);
    auto one = on(1, which), two = on(2, which);
    CHECK(one.first == two.first);
    CHECK(one.second == two.second);
    if (which > 0) CHECK(one.second > 0);
  }
  int slowed = 0;
  for (int32_t a : on(2, 0).first) slowed += a == int32_t(kernels::Action::kSlow);
  CHECK(slowed > 0);  // the rule had work to do
  omp_set_num_threads(saved);
}

TEST_CASE(
    "cpa shield: where pilots follow every advisory it predicts the others flying theirs, elsewhere their speeds now") {
  // A 10 nm before the crossing holding 300 kt, B 7 nm behind it (17 nm out) at 300 kt speeding
  // up: at equal speeds they would pass 4.9 nm apart, B's speed-up brings it below the 4 nm needed
  for (bool non_compliance : {false, true}) {
    CAPTURE(non_compliance);
    core::Scenario sc = crossing_scenario();
    if (non_compliance) sc.uncertainty.ignore = {0.05, 0.05};
    core::Sector sec = core::build_sector(sc);
    core::BatchState b;
    kernels::init_batch(b, sec, 1, 1);
    const int sa = sec.routes[0].first_slot, sb = sec.routes[1].first_slot;
    REQUIRE(sa < sb);  // A is judged first
    test::place(b, sec, sa, 0, 40, 300);
    test::place(b, sec, sb, 0, 33, 300);
    core::AlignedVec<int32_t> act(b.n_lanes(), int32_t(kernels::Action::kHold));
    act[b.slot_index(sb, 0)] = int32_t(kernels::Action::kFast);
    CHECK(kernels::cpa_shield_actions(b, sec, act.data()) == 1);
    if (!non_compliance) {
      // A sees B's speed-up coming and speeds away; B, judged against A's new advisory, keeps its own
      CHECK(act[b.slot_index(sa, 0)] == int32_t(kernels::Action::kFast));
      CHECK(act[b.slot_index(sb, 0)] == int32_t(kernels::Action::kFast));
    } else {
      // B may not do what it is told: A judges it at its speed now (safe) and holds; B's speed-up
      // is replaced
      CHECK(act[b.slot_index(sa, 0)] == int32_t(kernels::Action::kHold));
      CHECK(act[b.slot_index(sb, 0)] == int32_t(kernels::Action::kSlow));
    }
    // B 12 nm behind A, A slowing and B speeding up: either alone, against the other at its speed
    // now, stays clear; together they close in. Where every advisory is followed A speeds away
    // instead; where pilots may not follow both advisories stay
    test::place(b, sec, sb, 0, 28, 300);
    act[b.slot_index(sa, 0)] = int32_t(kernels::Action::kSlow);
    act[b.slot_index(sb, 0)] = int32_t(kernels::Action::kFast);
    CHECK(kernels::cpa_shield_actions(b, sec, act.data()) == (non_compliance ? 0 : 1));
    CHECK(act[b.slot_index(sa, 0)] == int32_t(non_compliance ? kernels::Action::kSlow : kernels::Action::kFast));
    CHECK(act[b.slot_index(sb, 0)] == int32_t(kernels::Action::kFast));
  }
}
