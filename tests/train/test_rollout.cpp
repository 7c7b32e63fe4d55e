#include <doctest/doctest.h>

#include <map>

#include "core/scenario.hpp"
#include "train/evaluate.hpp"
#include "train/rollout.hpp"

using namespace airlane;

TEST_CASE("every aircraft is its own trajectory: slot reuse and auto-reset never link two aircraft") {
  core::Sector sec = core::build_sector(core::load_scenario("case2"));
  train::Policy pol(train::shape_for(sec), 2);
  train::init_params(pol.shape(), pol.params.data(), 1);
  train::Collector col(sec, 16, 3);
  train::Rollout ro;
  std::vector<train::FinishedEpisode> done;
  // long enough for exits, slot reuse and at least one episode end with auto-reset
  col.collect(pol, 500, ro, done);
  REQUIRE(ro.n > 1000);
  REQUIRE(!done.empty());
  std::map<uint64_t, std::vector<std::size_t>> by_aircraft;
  std::map<int32_t, std::vector<uint64_t>> lane_occupants;
  int terminal = 0, reused = 0;
  for (std::size_t q = 0; q < ro.n; ++q) {
    by_aircraft[ro.aircraft[q]].push_back(q);
    auto& occ = lane_occupants[ro.lane[q]];
    if (occ.empty() || occ.back() != ro.aircraft[q]) occ.push_back(ro.aircraft[q]);
    if (ro.next[q] >= 0) {
      // links go forward in time, within one aircraft and one slot
      CHECK(std::size_t(ro.next[q]) > q);
      CHECK(ro.aircraft[ro.next[q]] == ro.aircraft[q]);
      CHECK(ro.lane[ro.next[q]] == ro.lane[q]);
      CHECK(ro.terminal[q] == 0);
    }
    terminal += ro.terminal[q];
  }
  for (const auto& [lane, occ] : lane_occupants) reused += occ.size() > 1;
  CHECK(reused > 0);  // the test saw slots taken over by new aircraft
  CHECK(terminal > 0);
  for (const auto& [id, qs] : by_aircraft) {
    // one chain per aircraft: consecutive transitions linked, only the last may be terminal
    for (std::size_t k = 0; k + 1 < qs.size(); ++k) CHECK(ro.next[qs[k]] == int32_t(qs[k + 1]));
    CHECK(ro.next[qs.back()] == -1);
    for (std::size_t k = 0; k + 1 < qs.size(); ++k) CHECK(ro.terminal[qs[k]] == 0);
  }
}

TEST_CASE("chains cut at the horizon bootstrap from the critic; terminal ones do not") {
  core::Sector sec = core::build_sector(core::load_scenario("case1"));
  train::Policy pol(train::shape_for(sec), 1);
  train::init_params(pol.shape(), pol.params.data(), 2);
  train::Collector col(sec, 16, 4);
  train::Rollout ro;
  std::vector<train::FinishedEpisode> done;
  col.collect(pol, 30, ro, done);
  int cut = 0;
  for (std::size_t q = 0; q < ro.n; ++q) {
    if (ro.next[q] < 0 && !ro.terminal[q]) {
      ++cut;
      CHECK(ro.boot[q] != 0.0f);
    }
    if (ro.terminal[q]) CHECK(ro.boot[q] == 0.0f);
  }
  CHECK(cut > 0);
}

TEST_CASE("an instance does the same wherever it runs: blocks of a run with their offsets equal the whole batch") {
  core::Sector sec = core::build_sector(core::load_scenario("case2"));
  train::Policy pol(train::shape_for(sec), 2);
  train::init_params(pol.shape(), pol.params.data(), 1);
  const int E = 40, S = 8;
  // the whole run in one collector, and the same run as the blocks of shards [0, 3) and [3, 8)
  train::Collector whole(sec, E, 9, kernels::Impl::kSimd, train::Placement{0, E, S});
  const int cut = train::block_lo(E, S, 3);  // instance 15
  train::Collector lo(sec, cut, 9, kernels::Impl::kSimd, train::Placement{0, E, S});
  train::Collector hi(sec, E - cut, 9, kernels::Impl::kSimd, train::Placement{cut, E, S});
  train::Rollout rw, rl, rh;
  std::vector<train::FinishedEpisode> dw, dl, dh;
  for (int round = 0; round < 6; ++round) {  // 6 x 100 decision steps: episodes end and reset
    whole.collect(pol, 100, rw, dw);
    lo.collect(pol, 100, rl, dl);
    hi.collect(pol, 100, rh, dh);
    REQUIRE(core::first_difference(lo.env(), whole.env(), cut, 0) == "");
    REQUIRE(core::first_difference(hi.env(), whole.env(), E - cut, cut) == "");
    REQUIRE(rl.n + rh.n == rw.n);
  }
  // finished episodes carry the instance's index in the run; shards are the blocks
  REQUIRE(!dh.empty());
  for (const auto& f : dh) CHECK(f.env >= cut);
  for (std::size_t q = 0; q < rh.n; ++q)
    CHECK(rh.shard[q] == train::Placement{cut, E, S}.shard_of(cut + int(rh.lane[q] % hi.env().n_env_pad)));
  CHECK(train::Placement{0, E, S}.shard_of(0) == 0);
  CHECK(train::Placement{0, E, S}.shard_of(4) == 0);
  CHECK(train::Placement{0, E, S}.shard_of(5) == 1);
  CHECK(train::Placement{0, E, S}.shard_of(39) == 7);
  // the blocks joined back into one batch (what a checkpoint under MPI holds) hash as the whole
  core::BatchState joined;
  core::allocate_batch(joined, sec, E, 9);
  core::copy_instances(lo.env(), 0, joined, 0, cut);
  core::copy_instances(hi.env(), 0, joined, cut, E - cut);
  CHECK(core::hash_state(joined) == core::hash_state(whole.env()));
  CHECK_THROWS_AS(core::copy_instances(hi.env(), 0, joined, cut + 1, E - cut), core::InputError);
}

TEST_CASE("behind a shield the policy's action is stored, the shield's flown, and a replaced one costs the penalty") {
  // an untrained policy in dense traffic: the cpa shield replaces some of its actions
  core::Sector sec = core::build_sector(core::load_scenario("case1-dense"));
  train::Policy pol(train::shape_for(sec), 1);
  train::init_params(pol.shape(), pol.params.data(), 5);
  const int E = 16;
  const float penalty = 0.25f;
  train::Collector col(sec, E, 7);
  col.set_shield(kernels::Shield::kCpa, penalty);
  // the same instances stepped here by hand: the policy's actions, the shield over them, the step
  core::BatchState twin;
  core::allocate_batch(twin, sec, E, 7);
  core::copy_instances(col.env(), 0, twin, 0, E);
  core::AlignedVec<int32_t> learned(twin.n_lanes()), flown(twin.n_lanes());
  train::ActBatch ab;
  train::Rollout ro;
  std::vector<train::FinishedEpisode> done;
  int64_t replaced = 0, penalised = 0, stored = 0;
  for (int t = 0; t < 120; ++t) {
    for (std::size_t i = 0; i < twin.n_lanes(); ++i) learned[i] = 1;
    train::act_batch(pol, twin, sec, /*greedy=*/false, col.seed(), learned.data(), ab);
    std::copy(learned.data(), learned.data() + twin.n_lanes(), flown.data());
    const int n = kernels::shield_actions(kernels::Shield::kCpa, twin, sec, flown.data());
    std::vector<int32_t> lanes(ab.lane.begin(), ab.lane.begin() + ab.n);
    kernels::step(twin, sec, flown.data(), kernels::Impl::kSimd, 1);
    const int64_t before = col.shield_interventions;
    col.collect(pol, 1, ro, done);
    REQUIRE(core::first_difference(col.env(), twin) == "");  // the shield's actions were flown
    CHECK(col.shield_interventions - before == n);
    REQUIRE(ro.n == lanes.size());
    for (std::size_t q = 0; q < ro.n; ++q) {
      const int32_t i = lanes[q];
      REQUIRE(ro.lane[q] == i);
      CHECK(ro.action[q] == learned[std::size_t(i)]);  // the policy's, for its gradient
      const bool swapped = learned[std::size_t(i)] != flown[std::size_t(i)];
      CHECK(ro.reward[q] == twin.reward[std::size_t(i)] - (swapped ? penalty : 0.0f));
      penalised += swapped;
      ++stored;
    }
    replaced += n;
  }
  CHECK(replaced > 0);
  CHECK(penalised == replaced);  // every replacement changed an action, and each cost the penalty once
  CHECK(replaced < stored);
}
