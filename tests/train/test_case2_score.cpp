// the long check (label slow): the mlp preset on case2 with a fixed seed reaches the paper's
// score over 200 greedy evaluation episodes
#include <doctest/doctest.h>

#include <filesystem>

#include "core/scenario.hpp"
#include "train/evaluate.hpp"
#include "train/trainer.hpp"

using namespace airlane;

TEST_CASE("case2, mlp preset, seed 1, 300 iterations: mean goals >= 29.9 and median 30 over 200 episodes") {
  std::string d = (std::filesystem::temp_directory_path() / ("airlane_case2_" + std::to_string(::getpid()))).string();
  train::TrainConfig c = train::preset_config("mlp");
  c.scenario = "case2";
  c.iterations = 300;
  c.threads = 2;
  REQUIRE(train::run_training(c, d, false, true).exit_code == 0);
  core::Sector sec = core::build_sector(core::load_scenario("case2"));
  auto lp = train::load_policy(d + "/ckpt_best.bin", 2);
  auto eps = train::evaluate_policy(sec, *lp.policy, 200, 2024, true, 2);
  std::vector<double> goals;
  for (const auto& e : eps) goals.push_back(e.m.goals);
  auto s = core::summarize("goals", goals);
  MESSAGE("case2 mean goals " << s.mean << " +- " << s.std << ", median " << s.median);
  CHECK(s.mean >= 29.9);
  CHECK(s.median == 30.0);
  std::filesystem::remove_all(d);
}
