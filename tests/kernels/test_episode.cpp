#include <doctest/doctest.h>

#include <cstdint>
#include <map>
#include <set>

#include "core/atmosphere.hpp"
#include "kernels/control.hpp"
#include "kernels/runner.hpp"
#include "tests/helpers.hpp"

using namespace airlane;

namespace {

// steps instance 0 of a case until its first episode ends; calls f(b) after every step
template <class F>
int run_first_episode(core::BatchState& b, const core::Sector& sec, int action, F&& f) {
  core::AlignedVec<int32_t> a(b.n_lanes(), action);
  for (int t = 1; t < 100000; ++t) {
    kernels::step(b, sec, a.data(), kernels::Impl::kSimd, 1);
    f(b);
    if (b.episode_done[0]) return t;
  }
  return -1;
}

}  // namespace

TEST_CASE("an episode spawns its 30 aircraft per the arrival rule and ends when all have exited") {
  core::Sector sec = core::build_sector(core::load_scenario("case1"));
  core::BatchState b;
  kernels::init_batch(b, sec, 1, 5);
  // t = 0: the first aircraft of every route
  CHECK(b.n_active[0] == 3);
  std::map<int, std::vector<double>> spawn_times;  // route -> times
  for (int s = 0; s < b.n_slot; ++s)
    if (b.active[b.slot_index(s, 0)] != 0.0f) spawn_times[sec.slot_route[s]].push_back(0.0);
  int steps = run_first_episode(b, sec, 1, [&](const core::BatchState& st) {
    if (st.episode_done[0]) return;
    for (int s = 0; s < st.n_slot; ++s) {
      std::size_t i = st.slot_index(s, 0);
      if (st.fresh[i] != 0.0f) spawn_times[sec.slot_route[s]].push_back(st.t_spawn[i]);
    }
  });
  REQUIRE(steps > 0);
  const core::EpisodeMetrics& m = b.finished[0];
  CHECK(m.spawned == 30);
  CHECK(m.exited == 30);
  CHECK(m.goals + m.conflicted == 30);
  CHECK(m.spawn_delayed == 0);
  std::size_t total = 0;
  for (auto& [r, times] : spawn_times) {
    total += times.size();
    for (std::size_t k = 1; k < times.size(); ++k) {
      double gap = times[k] - times[k - 1];
      CHECK((gap == 240 || gap == 300 || gap == 360));
    }
  }
  CHECK(total == 30);
  // holding the initial speed costs no delay beyond the rounding of exits to whole sub-steps
  CHECK(m.mean_delay_s() >= 0.0);
  CHECK(m.mean_delay_s() < 1.0);
}

TEST_CASE("flying everything slow shows its cost as delay; fast shows a gain") {
  core::Sector sec = core::build_sector(core::load_scenario("case2"));
  for (int action : {0, 2}) {
    core::BatchState b;
    kernels::init_batch(b, sec, 1, 5);
    REQUIRE(run_first_episode(b, sec, action, [](const core::BatchState&) {}) > 0);
    double d = b.finished[0].mean_delay_s();
    // 118.31 nm at 404.5 kt is 1053 s; at 207 kt ~2030 s with the deceleration
    if (action == 0)
      CHECK(d > 800);
    else
      CHECK(d < -150);
  }
}

TEST_CASE("auto-reset: what a caller sees on the step an episode ends") {
  core::Sector sec = core::build_sector(core::load_scenario("case2"));
  core::BatchState b;
  kernels::init_batch(b, sec, 2, 9);
  int departed_on_last = 0;
  int steps = run_first_episode(b, sec, 1, [&](const core::BatchState& st) {
    if (!st.episode_done[0]) return;
    for (int s = 0; s < st.n_slot; ++s) departed_on_last += st.departed[st.slot_index(s, 0)] != 0.0f;
  });
  REQUIRE(steps > 0);
  CHECK(departed_on_last >= 1);
  CHECK(b.episode[0] == 1);
  CHECK(b.sub_index[0] == 0.0f);
  CHECK(b.n_active[0] == 2);  // the new episode's first aircraft, one per route
  CHECK(b.t_end_s[0] == doctest::Approx(12.0 * steps));
  int fresh = 0;
  for (int s = 0; s < b.n_slot; ++s) {
    std::size_t i = b.slot_index(s, 0);
    if (b.fresh[i] != 0.0f) {
      ++fresh;
      CHECK(b.ac_id[i] < 2);
      CHECK(b.along[i] == 0.0f);
    }
  }
  CHECK(fresh == 2);
  CHECK(b.current[0].spawned == 2);
  // the other instance is undisturbed by instance 0's reset and actions: flown beside an instance 0
  // that does something else (slow throughout), it is the same bit for bit
  core::BatchState c;
  kernels::init_batch(c, sec, 2, 9);
  core::AlignedVec<int32_t> a(c.n_lanes(), 1);
  for (int s = 0; s < c.n_slot; ++s) a[c.slot_index(s, 0)] = 0;
  for (int t = 0; t < steps; ++t) kernels::step(c, sec, a.data(), kernels::Impl::kSimd, 1);
  CHECK(c.episode[0] == 0);  // instance 0 really was different: slow, it has not finished yet
  for (int s = 0; s < b.n_slot; ++s) {
    std::size_t i = b.slot_index(s, 1);
    CHECK(b.active[i] == c.active[i]);
    CHECK(b.along[i] == c.along[i]);
    CHECK(b.tas[i] == c.tas[i]);
    CHECK(b.ac_id[i] == c.ac_id[i]);
  }
  CHECK(b.episode[1] == c.episode[1]);
  CHECK(b.current[1].spawned == c.current[1].spawned);
  CHECK(b.sub_index[1] == c.sub_index[1]);
}

TEST_CASE("same seed gives the same episodes; another seed different ones") {
  core::Sector sec = core::build_sector(core::load_scenario("case1"));
  auto hash_after = [&](uint64_t seed) {
    core::BatchState b;
    kernels::init_batch(b, sec, 8, seed);
    core::AlignedVec<int32_t> a(b.n_lanes(), 1);
    for (int t = 0; t < 150; ++t) {
      kernels::random_actions(b, sec, a.data());
      kernels::step(b, sec, a.data(), kernels::Impl::kSimd, 2);
    }
    return core::hash_state(b);
  };
  CHECK(hash_after(3) == hash_after(3));
  CHECK(hash_after(3) != hash_after(4));
}

TEST_CASE("the state's arrays share one block; a copy owns its own and flies on alone") {
  core::Sector sec = core::build_sector(core::load_scenario("case1"));
  core::BatchState b;
  kernels::init_batch(b, sec, 8, 5);
  const unsigned char* lo = b.arena.get();
  for (const void* p : {static_cast<const void*>(b.along.data()), static_cast<const void*>(b.obs.data()),
                        static_cast<const void*>(b.ac_id.data()), static_cast<const void*>(b.pair_los.data())}) {
    CHECK(static_cast<const unsigned char*>(p) >= lo);
    CHECK(reinterpret_cast<std::uintptr_t>(p) % 64 == 0);
  }
  CHECK(reinterpret_cast<const unsigned char*>(b.obs.data() + b.obs.size()) <= b.pair_los.data());  // list order
  core::AlignedVec<int32_t> a(b.n_lanes(), 2);
  auto fly = [&](core::BatchState& s, int steps) {
    for (int t = 0; t < steps; ++t) kernels::step(s, sec, a.data(), kernels::Impl::kSimd, 1);
  };
  fly(b, 20);
  core::BatchState c = b;
  CHECK(c.along.data() != b.along.data());
  CHECK(core::hash_state(c) == core::hash_state(b));
  fly(c, 20);
  const uint64_t c_after = core::hash_state(c);
  // b's block may go (b allocated again, here from scratch): the copy is unaffected
  kernels::init_batch(b, sec, 8, 5);
  CHECK(core::hash_state(c) == c_after);
  fly(b, 40);
  CHECK(core::hash_state(b) == c_after);
  core::BatchState d;
  d = std::move(c);
  CHECK(core::hash_state(d) == c_after);
}

TEST_CASE("the rule-based baseline beats holding speed on case1") {
  core::Sector sec = core::build_sector(core::load_scenario("case1"));
  kernels::RunOptions ro;
  ro.envs = 16;
  ro.episodes = 1;
  ro.seed = 11;
  double goals[2] = {0, 0};
  int k = 0;
  for (auto which : {kernels::Baseline::kHold, kernels::Baseline::kRule}) {
    kernels::BaselineController ctl(which);
    for (const auto& r : kernels::run_episodes(sec, ctl, ro)) goals[k] += r.m.goals;
    ++k;
  }
  CHECK(goals[1] > goals[0]);
  CHECK(goals[1] / 16 > 25.0);
}

TEST_CASE("initial speed uniform in a CAS range; exponential arrivals have the configured mean") {
  core::Scenario s = core::load_scenario("case2");
  s.initial_cas_uniform = true;
  s.initial_cas_lo_kt = 250;
  s.initial_cas_hi_kt = 300;
  for (auto& r : s.routes) {
    r.arrival.kind = core::ArrivalKind::kExponential;
    r.arrival.mean_s = 400;
  }
  core::Sector sec = core::build_sector(s);
  CHECK(sec.n_slot == 2 * 30);  // exponential gaps have no lower bound: a route may hold every aircraft
  core::BatchState b;
  kernels::init_batch(b, sec, 64, 8);
  double lo = core::cas_to_tas_kt(250, 250), hi = core::cas_to_tas_kt(300, 250);
  std::set<float> speeds;
  int spawns = 0;
  core::AlignedVec<int32_t> a(b.n_lanes(), 1);
  // 150 steps = 1800 s; a Poisson process of rate 1/400 s plus the one at t = 0 gives 5.5 per route
  for (int t = 0; t < 150; ++t) {
    for (int e = 0; e < 64; ++e)
      for (int sl = 0; sl < b.n_slot; ++sl) {
        std::size_t i = b.slot_index(sl, e);
        bool is_new = (t == 0 && b.active[i] != 0.0f) || (t > 0 && b.fresh[i] != 0.0f);
        if (!is_new) continue;
        ++spawns;
        CHECK(b.tas_init[i] >= float(lo) - 1e-3f);
        CHECK(b.tas_init[i] <= float(hi) + 1e-3f);
        speeds.insert(b.tas_init[i]);
      }
    kernels::step(b, sec, a.data(), kernels::Impl::kSimd, 1);
  }
  CHECK(speeds.size() > 100);
  double per_route = double(spawns) / (64 * 2);
  CHECK(per_route == doctest::Approx(1 + 1800.0 / 400).epsilon(0.11));  // 5.5 +- 0.6 (3 sigma)
}
