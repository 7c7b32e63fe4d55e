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
