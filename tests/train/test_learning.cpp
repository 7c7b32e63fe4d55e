// a small, fixed-seed training on case2 must beat the untrained policy
#include <doctest/doctest.h>

#include <filesystem>

#include "core/scenario.hpp"
#include "train/evaluate.hpp"
#include "train/trainer.hpp"

using namespace airlane;

TEST_CASE("a short case2 training improves mean goals over the untrained policy") {
  std::string d = (std::filesystem::temp_directory_path() / ("airlane_learn_" + std::to_string(::getpid()))).string();
  train::TrainConfig c = train::preset_config("mlp");
  c.scenario = "case2";
  c.iterations = 40;
  c.threads = 2;
  c.select_every = 40;
  c.select_episodes = 32;
  train::TrainResult r = train::run_training(c, d, false, true);
  REQUIRE(r.exit_code == 0);
  core::Sector sec = core::build_sector(core::load_scenario("case2"));
  train::Policy untrained(train::shape_for(sec), 2);
  train::init_params(untrained.shape(), untrained.params.data(), c.seed);
  auto trained = train::load_policy(d + "/ckpt_last.bin", 2);
  auto mean_goals = [](const std::vector<kernels::EpisodeRecord>& eps) {
    double g = 0;
    for (const auto& e : eps) g += e.m.goals;
    return g / double(eps.size());
  };
  double before = mean_goals(train::evaluate_policy(sec, untrained, 64, 77, true, 2));
  double after = mean_goals(train::evaluate_policy(sec, *trained.policy, 64, 77, true, 2));
  MESSAGE("mean goals untrained " << before << ", after 40 iterations " << after);
  CHECK(after > before + 2.0);
  std::filesystem::remove_all(d);
}
