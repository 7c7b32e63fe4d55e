#include <doctest/doctest.h>
#include <fmt/format.h>

#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <nlohmann/json.hpp>
#include <sstream>

#include "core/io.hpp"
#include "core/scenario.hpp"
#include "train/checkpoint.hpp"
#include "train/evaluate.hpp"
#include "train/export.hpp"
#include "train/runlog.hpp"
#include "train/trainer.hpp"

using namespace airlane;
namespace fs = std::filesystem;

namespace {

std::string tmpdir(const std::string& name) {
  std::string d = (fs::temp_directory_path() / ("airlane_test_" + name + "_" + std::to_string(::getpid()))).string();
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

train::TrainConfig small_config(int64_t iterations) {
  train::TrainConfig c = train::preset_config("mlp");
  c.scenario = "case2";
  c.envs = 16;
  c.horizon = 16;
  c.iterations = iterations;
  c.threads = 2;
  c.select_every = 2;
  c.select_episodes = 4;
  c.save_every = 1;
  c.update.minibatch = 512;
  c.param_ema = 0.9f;
  c.confirm_episodes = 8;
  return c;
}

// for tests of the training state (parameters, optimiser, simulators), not of selection: one evaluation
// at the end, of one episode per sector (an evaluation flies whole episodes: most of a small run's time)
train::TrainConfig eval_once(train::TrainConfig c) {
  c.select_every = 1000;
  c.select_episodes = 1;
  c.confirm_episodes = 0;
  return c;
}

// the InputError a training run stops with, "" when it runs
std::string training_error(const train::TrainConfig& c, const std::string& dir) {
  try {
    train::run_training(c, dir, false, true);
  } catch (const core::InputError& e) {
    return e.what();
  }
  return "";
}

std::string error_loading(const std::string& path) {
  try {
    train::load_checkpoint(path);
  } catch (const train::CheckpointError& e) {
    return e.what();
  }
  return "";
}

// an exported file as a PyTorch loader sees it: the header and each tensor's floats
struct Exported {
  nlohmann::json header;
  std::string bytes;
  std::size_t data0 = 0;
  std::vector<float> tensor(const std::string& name) const {
    auto off = header[name]["data_offsets"];
    std::size_t lo = off[0], hi = off[1];
    std::vector<float> v((hi - lo) / 4);
    std::memcpy(v.data(), bytes.data() + data0 + lo, hi - lo);
    return v;
  }
};

Exported read_export(const std::string& path) {
  Exported e;
  e.bytes = core::read_file(path);
  uint64_t n;
  std::memcpy(&n, e.bytes.data(), 8);
  REQUIRE(n % 8 == 0);
  e.header = nlohmann::json::parse(e.bytes.substr(8, n));
  e.data0 = 8 + n;
  return e;
}

// nn.Linear written out, in double: y = W x (+ b), W [out, in] row-major
std::vector<double> linear(const std::vector<float>& w, const std::vector<float>* bias, const std::vector<double>& x,
                           std::size_t out) {
  std::vector<double> y(out);
  for (std::size_t o = 0; o < out; ++o) {
    double s = bias ? (*bias)[o] : 0.0;
    for (std::size_t i = 0; i < x.size(); ++i) s += double(w[o * x.size() + i]) * x[i];
    y[o] = s;
  }
  return y;
}

std::vector<double> relu(std::vector<double> v) {
  for (auto& x : v) x = std::max(0.0, x);
  return v;
}

}  // namespace

TEST_CASE("CRC-32 of the standard check string") { CHECK(train::crc32("123456789", 9) == 0xCBF43926u); }

TEST_CASE("the progress line: whole seconds left (239.6 s reads 4:00), '-' for what is not known yet") {
  train::MetricsRow r;
  r.iteration = 12, r.agent_steps_per_s = 125000, r.mean_goals = NAN, r.eval_goals = 29.5, r.episodes = 0;
  const std::string line = train::progress_line(r, 40, 239.6);
  CHECK(line ==
        "iter    12 | episodes     40 |   0.12 M agent-steps/s | goals      - | LOS rate      - | eval  29.50 | ETA    "
        "4:00");
  r.mean_goals = 29.875, r.episodes = 8, r.los_rate = 0.0125;
  CHECK(train::progress_line(r, 48, INFINITY).find("goals  29.88 | LOS rate  1.25% | eval  29.50 | ETA       -") !=
        std::string::npos);
  CHECK(train::progress_line(r, 48, -3).find("ETA    0:00") != std::string::npos);  // past the budget: 0, not negative
}

TEST_CASE("same seed and thread count: the same training, bitwise; K + resume + K = 2K") {
  std::string a = tmpdir("a"), b = tmpdir("b");
  auto keeping = small_config(4);
  keeping.keep_every = 2;  // keeps policies; trains the same
  REQUIRE(train::run_training(keeping, a, false, true).exit_code == 0);
  REQUIRE(train::run_training(small_config(2), b, false, true).exit_code == 0);
  REQUIRE(train::run_training(small_config(4), b, true, true).exit_code == 0);
  train::Checkpoint ca = train::load_checkpoint(a + "/ckpt_last.bin");
  train::Checkpoint cb = train::load_checkpoint(b + "/ckpt_last.bin");
  CHECK(ca.params == cb.params);
  CHECK(ca.live_params == cb.live_params);
  CHECK(ca.params != ca.live_params);  // the kept policy is the average
  CHECK(ca.adam.m == cb.adam.m);
  CHECK(ca.adam.t == cb.adam.t);
  CHECK(ca.env_states == cb.env_states);
  CHECK(ca.meta.iteration == 4);
  // keep_every 2: the policies of iterations 2 and 4; iteration 2's scores again as its evaluation logged
  CHECK(fs::exists(a + "/ckpt_2.bin"));
  CHECK(!fs::exists(a + "/ckpt_1.bin"));
  CHECK(!fs::exists(a + "/ckpt_3.bin"));
  CHECK(train::load_checkpoint(a + "/ckpt_4.bin").params == ca.params);
  CHECK(!fs::exists(b + "/ckpt_2.bin"));
  {
    std::stringstream rows(core::read_file(a + "/metrics.csv"));
    std::string header, row;
    std::getline(rows, header);
    for (int k = 0; k < 2; ++k) std::getline(rows, row);  // iteration 2
    auto field = [&](const std::string& line, const std::string& name) {
      std::stringstream h(header), f(line);
      for (std::string hn, v; std::getline(h, hn, ',') && std::getline(f, v, ',');)
        if (hn == name) return v;
      return std::string();
    };
    core::Sector sec = core::build_sector(core::load_scenario("case2"));
    auto lp = train::load_policy(a + "/ckpt_2.bin", 2);
    auto s2 = train::selection_score(sec, *lp.policy, keeping, std::numeric_limits<double>::infinity());
    CHECK(fmt::format("{:.4f}", s2.goals) == field(row, "eval_goals"));
    CHECK(fmt::format("{:.2f}", s2.fuel_kg) == field(row, "eval_fuel_kg"));
  }
  // the logs carry every iteration once
  std::ifstream m(b + "/metrics.csv");
  int lines = 0;
  for (std::string l; std::getline(m, l);) ++lines;
  CHECK(lines == 5);
  CHECK(fs::exists(b + "/curve.svg"));
  CHECK(fs::exists(b + "/ckpt_best.bin"));
  // another seed trains differently
  std::string c = tmpdir("c");
  auto cfg = small_config(2);
  cfg.seed = 2;
  REQUIRE(train::run_training(cfg, c, false, true).exit_code == 0);
  CHECK(train::load_checkpoint(c + "/ckpt_last.bin").params != train::load_checkpoint(b + "/ckpt_last.bin").params);
  fs::remove_all(a);
  fs::remove_all(b);
  fs::remove_all(c);
}

TEST_CASE("a run logged before a metrics column existed resumes; the column reads nan for its old rows") {
  std::string d = tmpdir("oldlog");
  REQUIRE(train::run_training(small_config(2), d, false, true).exit_code == 0);
  // metrics.csv as an airlane without its last column (eval_fuel_kg) wrote it
  std::string old, csv = core::read_file(d + "/metrics.csv");
  std::stringstream in(csv);
  for (std::string l; std::getline(in, l);) old += l.substr(0, l.rfind(',')) + "\n";
  core::write_file_atomic(d + "/metrics.csv", old);
  REQUIRE(train::run_training(small_config(3), d, true, true).exit_code == 0);
  std::vector<std::string> rows;
  std::stringstream again(core::read_file(d + "/metrics.csv"));
  for (std::string l; std::getline(again, l);) rows.push_back(l);
  REQUIRE(rows.size() == 4);
  auto last = [](const std::string& row) { return row.substr(row.rfind(',') + 1); };
  CHECK(last(rows[0]) == "eval_fuel_kg");
  CHECK(last(rows[2]) == "nan");  // iteration 2 evaluated (select_every 2), its fuel column lost
  CHECK(last(rows[3]) != "nan");  // the last iteration evaluates: its fuel per aircraft
  CHECK(std::stod(last(rows[3])) > 2000);
  // a header that is not this airlane's leading columns is still refused
  core::write_file_atomic(d + "/metrics.csv", "iteration,elapsed,agent_steps\n1,2,3\n");
  CHECK_THROWS_WITH_AS(train::run_training(small_config(4), d, true, true),
                       doctest::Contains("metrics.csv: line 1: unexpected header"), core::InputError);
  fs::remove_all(d);
}

TEST_CASE("the update's shards fix the result: 1 thread = 2 threads bitwise; another shard count differs") {
  auto run = [](int threads, int shards, bool precision_bf16) {
    std::string d =
        tmpdir("th" + std::to_string(threads) + "s" + std::to_string(shards) + (precision_bf16 ? "b" : "f"));
    auto c = eval_once(small_config(3));
    c.threads = threads, c.shards = shards;
    if (precision_bf16) c.precision = "bf16";
    REQUIRE(train::run_training(c, d, false, true).exit_code == 0);
    auto p = train::load_checkpoint(d + "/ckpt_last.bin").live_params;
    fs::remove_all(d);
    return p;
  };
  for (bool bf16 : {false, true}) {
    auto one = run(1, 8, bf16);
    CHECK(one == run(2, 8, bf16));
    CHECK(one != run(2, 4, bf16));
  }
  CHECK(run(1, 3, false) == run(2, 3, false));  // 3 shards on 2 threads: uneven blocks, a lopsided tree
}

TEST_CASE("several sectors and a generated family: one policy, every sector's simulator saved; resume is bitwise") {
  auto several = [](int64_t it) {
    auto c = eval_once(small_config(it));
    c.scenario = "case2,case1";
    return c;
  };
  auto family = [](int64_t it) {
    auto c = eval_once(small_config(it));
    c.family = "generated";
    c.family_sectors = 2, c.family_redraw = 2, c.family_eval_sectors = 2;
    return c;
  };
  for (auto make : {+several, +family}) {
    std::string a = tmpdir("ma"), b = tmpdir("mb");
    REQUIRE(train::run_training(make(5), a, false, true).exit_code == 0);
    REQUIRE(train::run_training(make(3), b, false, true).exit_code == 0);  // stops inside the second draw
    REQUIRE(train::run_training(make(5), b, true, true).exit_code == 0);   // resumes across the third
    train::Checkpoint ca = train::load_checkpoint(a + "/ckpt_last.bin");
    train::Checkpoint cb = train::load_checkpoint(b + "/ckpt_last.bin");
    CHECK(ca.env_states.size() == 2);
    CHECK(ca.params == cb.params);
    CHECK(ca.live_params == cb.live_params);
    CHECK(ca.adam.m == cb.adam.m);
    CHECK(ca.env_states == cb.env_states);
    fs::remove_all(a);
    fs::remove_all(b);
  }
  // the family's sectors change with the draw: iteration 5 trains on draw 2, not draw 0's sectors
  std::string d = tmpdir("md");
  auto c = family(1);
  REQUIRE(train::run_training(c, d, false, true).exit_code == 0);
  std::string first = train::load_checkpoint(d + "/ckpt_last.bin").meta.scenario.dump();
  c.iterations = 5;
  REQUIRE(train::run_training(c, d, true, true).exit_code == 0);
  CHECK(train::load_checkpoint(d + "/ckpt_last.bin").meta.scenario.dump() != first);
  fs::remove_all(d);
}

TEST_CASE("arrival scales: every sector at every traffic density, named after its multiplier") {
  train::TrainConfig c;
  c.scenario = "case1,case2";
  c.scenario_patch["reward"] = {{"delay_per_s", 0.001}};
  c.arrival_scales = "0.5,1,0.5";  // sorted lightest first, the repeat dropped
  std::vector<core::Scenario> s = train::training_scenarios(c, 0);
  REQUIRE(s.size() == 4);
  CHECK(s[0].name == "case1@x1");
  CHECK(s[1].name == "case1@x0.5");
  CHECK(s[2].name == "case2@x1");
  CHECK(s[3].name == "case2@x0.5");
  CHECK(s[1].routes[0].arrival.choices_s == std::vector<double>{120, 150, 180});  // case1: {240, 300, 360} s
  CHECK(core::arrivals_per_hour(s[1]) == doctest::Approx(72.0));                  // 3 routes x 3600 / 150 s
  CHECK(core::arrivals_per_hour(s[2]) == doctest::Approx(24.0));
  CHECK(s[3].reward_delay_per_s == 0.001);  // the config applies to the scaled copies too
  CHECK(s[3].reward_los_nm == 3.0);
  c.scenario_patch["reward"]["los_nm"] =
      4;  // a training buffer: the reward's LOS distance moves, the separation does not
  s = train::training_scenarios(c, 0);
  for (const core::Scenario& x : s) {
    CHECK(x.reward_los_nm == 4.0);
    CHECK(x.separation_nm == 3.0);
  }
  c.scenario_patch["reward"]["los_nm"] = 11;
  CHECK_THROWS_WITH_AS(train::training_scenarios(c, 0),
                       doctest::Contains("scenario_patch (over case1): reward.outer_nm"), core::InputError);
  c.scenario_patch = nlohmann::json::object();
  c.arrival_scales = "1,0";
  CHECK_THROWS_WITH_AS(train::training_scenarios(c, 0),
                       "arrival_scales: expected comma-separated numbers in (0, 100], got \"0\"", core::InputError);
}

TEST_CASE("--init starts from a checkpoint's policy; a network of another shape is refused") {
  std::string a = tmpdir("ia"), b = tmpdir("ib");
  REQUIRE(train::run_training(small_config(2), a, false, true).exit_code == 0);
  auto c = small_config(1);
  c.init = a + "/ckpt_last.bin";
  c.param_ema = 0;  // the kept policy = the weights after one update from the initial ones
  c.scenario = "case1";
  REQUIRE(train::run_training(c, b, false, true).exit_code == 0);
  auto init = train::load_checkpoint(a + "/ckpt_last.bin").params;
  auto after = train::load_checkpoint(b + "/ckpt_last.bin").params;
  double moved = 0, norm = 0;
  for (std::size_t k = 0; k < init.size(); ++k) moved += std::fabs(after[k] - init[k]), norm += std::fabs(init[k]);
  CHECK(moved > 0);
  CHECK(moved < 0.05 * norm);  // one small step from the warm start, not a fresh initialisation
  core::Scenario wide = core::load_scenario("case2");
  wide.neighbours = 4;
  std::string f = b + "/wide.json";
  core::write_file_atomic(f, core::scenario_to_json(wide));
  c.scenario = f;
  std::string msg = training_error(c, tmpdir("ic"));
  CHECK(msg.find("--init: its network is paper encoder, 6 + 24 inputs (paper observation), encoder width 32, "
                 "hidden 256; this run's (scenario case2) is paper encoder, 6 + 32 inputs") != std::string::npos);
  fs::remove_all(a);
  fs::remove_all(b);
}

TEST_CASE("weight averaging: warm-up, then the configured decay; 0 copies the live weights") {
  std::vector<float> avg = {1, 2}, live = {3, 6};
  train::average_params(avg, live, 0.98f, 1);  // d = 2/11
  CHECK(avg[0] == doctest::Approx(2.0 / 11 * 1 + 9.0 / 11 * 3).epsilon(1e-6));
  CHECK(avg[1] == doctest::Approx(2.0 / 11 * 2 + 9.0 / 11 * 6).epsilon(1e-6));
  avg = {1, 2};
  train::average_params(avg, live, 0.98f, 1000);  // (1001/1010) > 0.98
  CHECK(avg[0] == doctest::Approx(0.98 * 1 + 0.02 * 3).epsilon(1e-6));
  train::average_params(avg, live, 0.0f, 1000);
  CHECK(avg == live);
  // a run without averaging keeps the live weights
  std::string d = tmpdir("noavg");
  auto cfg = small_config(2);
  cfg.param_ema = 0;
  REQUIRE(train::run_training(cfg, d, false, true).exit_code == 0);
  train::Checkpoint ck = train::load_checkpoint(d + "/ckpt_last.bin");
  CHECK(ck.params == ck.live_params);
  fs::remove_all(d);
}

TEST_CASE("the best checkpoint's score is over the screening and the confirmation episodes together") {
  std::string d = tmpdir("confirm");
  auto cfg = small_config(1);  // one evaluation: always a candidate, always confirmed
  REQUIRE(train::run_training(cfg, d, false, true).exit_code == 0);
  train::Checkpoint ck = train::load_checkpoint(d + "/ckpt_best.bin");
  double saved = ck.meta.best_score;
  core::Sector sec = core::build_sector(core::load_scenario("case2"));
  auto lp = train::load_policy(d + "/ckpt_best.bin", 2);
  // the selection function the trainer uses gives the saved score for this policy
  train::SelectionScore sel = train::selection_score(sec, *lp.policy, cfg, -1e300);
  CHECK(sel.confirmed);
  CHECK(sel.episodes == cfg.select_episodes + cfg.confirm_episodes);
  CHECK(sel.score == saved);
  // and that score is the one of the screening and confirmation episodes together, recomputed here
  auto eps = train::evaluate_policy(sec, *lp.policy, cfg.select_episodes, cfg.seed + train::kScreenSeed, true, 2);
  auto more = train::evaluate_policy(sec, *lp.policy, cfg.confirm_episodes, cfg.seed + train::kConfirmSeed, true, 2);
  eps.insert(eps.end(), more.begin(), more.end());
  double goals = 0, delay = 0;
  for (const auto& r : eps) {
    goals += r.m.goals;
    delay += r.m.mean_delay_s();
  }
  goals /= double(eps.size());
  delay /= double(eps.size());
  CHECK(saved == doctest::Approx(goals - 1e-4 * std::max(0.0, delay)).epsilon(1e-12));
  // select_tiebreak fuel: among equal goals, less fuel per aircraft (1e-5 per kg), same episodes
  double fuel = 0;
  for (const auto& r : eps) fuel += r.m.mean_fuel_kg();
  fuel /= double(eps.size());
  REQUIRE(fuel > 2000);  // case2's B744s burn about 2,900 kg each
  auto by_fuel = cfg;
  by_fuel.select_tiebreak = "fuel";
  train::SelectionScore f = train::selection_score(sec, *lp.policy, by_fuel, -1e300);
  CHECK(f.fuel_kg == doctest::Approx(fuel).epsilon(1e-12));
  CHECK(f.score == doctest::Approx(goals - 1e-5 * fuel).epsilon(1e-12));
  CHECK_THROWS_WITH_AS(train::apply_config(by_fuel, nlohmann::json{{"select_tiebreak", "goals"}}, "cfg.json"),
                       doctest::Contains("cfg.json: select_tiebreak: expected delay or fuel, got \"goals\""),
                       core::InputError);
  // select_weight: a trade-off in place of the tiebreak, goals minus weight x kg (or x s late)
  auto fuel_weighed = cfg;
  fuel_weighed.select_tiebreak = "fuel", fuel_weighed.select_weight = 0.02;
  CHECK(train::selection_score(sec, *lp.policy, fuel_weighed, -1e300).score ==
        doctest::Approx(goals - 0.02 * fuel).epsilon(1e-12));
  auto by_delay = cfg;
  by_delay.select_weight = 0.5;
  CHECK(train::selection_score(sec, *lp.policy, by_delay, -1e300).score ==
        doctest::Approx(goals - 0.5 * std::max(0.0, delay)).epsilon(1e-12));
  for (const char* key : {"select_weight", "keep_every"}) {
    CHECK_THROWS_WITH_AS(
        train::apply_config(fuel_weighed, nlohmann::json{{key, -1}}, "cfg.json"),
        doctest::Contains(fmt::format("cfg.json: {}: expected a non-negative number, got -1", key).c_str()),
        core::InputError);
  }
  // and it differs from the screening score alone (a short training still loses aircraft)
  double screen = 0;
  for (int k = 0; k < cfg.select_episodes; ++k) screen += eps[k].m.goals;
  CHECK(screen / cfg.select_episodes != doctest::Approx(goals));
  fs::remove_all(d);
}

TEST_CASE("select worst scores several sectors by the lowest-scoring one, select mean by their mean") {
  std::string d = tmpdir("select");
  auto cfg = small_config(1);
  REQUIRE(train::run_training(cfg, d, false, true).exit_code == 0);
  auto lp = train::load_policy(d + "/ckpt_best.bin", 2);
  // case2 at two densities, as --arrival-scales 1,0.4 trains and selects on them
  core::Scenario sc = core::load_scenario("case2");
  core::Sector easy = core::build_sector(sc), dense = core::build_sector(core::scale_arrivals(sc, 0.4));
  std::vector<const core::Sector*> both = {&easy, &dense};
  // one sector on its own, with the episodes each of the two gets: max(16, n / 2)
  auto alone = [&](const core::Sector& s) {
    auto c = cfg;
    c.select_episodes = std::max(16, cfg.select_episodes / 2),
    c.confirm_episodes = std::max(16, cfg.confirm_episodes / 2);
    return train::selection_score(s, *lp.policy, c, -1e300);
  };
  train::SelectionScore a = alone(easy), b = alone(dense);
  REQUIRE(a.score != b.score);  // the densities differ for this barely trained policy
  const train::SelectionScore& low = a.score < b.score ? a : b;
  cfg.select = "worst";
  train::SelectionScore w = train::selection_score(both, *lp.policy, cfg, -1e300);
  CHECK(w.confirmed);
  CHECK(w.score == low.score);
  CHECK(w.episodes == a.episodes + b.episodes);
  cfg.select = "mean";
  train::SelectionScore m = train::selection_score(both, *lp.policy, cfg, -1e300);
  CHECK(m.score == doctest::Approx((a.score + b.score) / 2).epsilon(1e-12));
  CHECK(m.score > w.score);
  // a bad value names the field
  CHECK_THROWS_WITH_AS(train::apply_config(cfg, nlohmann::json{{"select", "best"}}, "cfg.json"),
                       doctest::Contains("cfg.json: select: expected mean or worst, got \"best\""), core::InputError);
  fs::remove_all(d);
}

TEST_CASE("every corruption class gets its own clear error") {
  std::string d = tmpdir("corrupt");
  REQUIRE(train::run_training(small_config(1), d, false, true).exit_code == 0);
  std::string good = core::read_file(d + "/ckpt_last.bin");
  auto write = [&](const std::string& name, const std::string& bytes) {
    std::string p = d + "/" + name;
    core::write_file_atomic(p, bytes);
    return p;
  };
  std::string p = write("truncated.bin", good.substr(0, good.size() - 100));
  CHECK(error_loading(p).find("truncated or padded") != std::string::npos);
  std::string flipped = good;
  flipped[flipped.size() / 2] ^= 0x01;
  p = write("flipped.bin", flipped);
  CHECK(error_loading(p) == p + ": CRC-32 mismatch: the file is corrupted");
  std::string v2 = good;
  v2[8] = 2;
  p = write("version.bin", v2);
  CHECK(error_loading(p) == p + ": checkpoint format version 2, this airlane reads version 3");
  p = write("notckpt.bin", "hello world, this is not a checkpoint file");
  CHECK(error_loading(p) == p + ": not an airlane checkpoint (bad magic)");
  // a well-formed file whose weights are not finite (CRC and all): refused, naming the tensor
  train::Checkpoint bad = train::load_checkpoint(d + "/ckpt_last.bin");
  bad.params[train::ParamLayout(bad.meta.shape).get("fc2.weight").offset + 7] = std::nanf("");
  p = d + "/nan.bin";
  train::save_checkpoint(p, bad);
  CHECK(error_loading(p) == p + ": policy parameter 7 of fc2.weight is nan");
  p = write("short.bin", good.substr(0, 12));
  CHECK(error_loading(p) == p + ": truncated header");
  // a file that cannot be read is an I/O failure (exit 1), not a damaged checkpoint
  CHECK_THROWS_WITH_AS(train::load_checkpoint(d + "/missing.bin"),
                       (d + "/missing.bin: cannot open (No such file or directory)").c_str(), core::IoError);
  // resuming with another scenario
  auto cfg = small_config(2);
  cfg.scenario = "case1";
  try {
    train::run_training(cfg, d, true, true);
    FAIL("resumed across scenarios");
  } catch (const train::CheckpointError& e) {
    CHECK(std::string(e.what()).find("trained on scenario \"case2\", but this run asks for \"case1\"") !=
          std::string::npos);
  }
  fs::remove_all(d);
}

TEST_CASE("safetensors export: PyTorch layout, and y = x W^T + b reproduces airlane's outputs") {
  std::string d = tmpdir("export");
  REQUIRE(train::run_training(small_config(1), d, false, true).exit_code == 0);
  train::export_safetensors(d + "/ckpt_last.bin", d + "/policy.safetensors");
  Exported ex = read_export(d + "/policy.safetensors");
  const nlohmann::json& h = ex.header;
  CHECK(h["__metadata__"]["ownship_size"] == "6");
  CHECK(h["__metadata__"]["neighbour_size"] == "24");
  CHECK(h["__metadata__"]["scenario"] == "case2");
  CHECK(h["fc1.weight"]["shape"] == nlohmann::json::array({256, 38}));
  CHECK(h["encoder.bias"]["shape"] == nlohmann::json::array({32}));
  CHECK(h["value.weight"]["dtype"] == "F32");
  // the PyTorch module, written out: relu(Linear) layers on [ownship, encoder(neighbours)]
  auto dense = [&](const char* layer, const std::vector<double>& x) {
    std::vector<float> b = ex.tensor(std::string(layer) + ".bias");
    return linear(ex.tensor(std::string(layer) + ".weight"), &b, x, b.size());
  };
  auto lp = train::load_policy(d + "/ckpt_last.bin", 1);
  train::MatX<float> x(5, 30), out(5, 4);
  for (int r = 0; r < 5; ++r)
    for (int c = 0; c < 30; ++c) x(r, c) = float(std::sin(r * 31 + c));
  lp.policy->infer(x, 5, out);
  for (int r = 0; r < 5; ++r) {
    std::vector<double> own(6), nb(24);
    for (int c = 0; c < 6; ++c) own[c] = x(r, c);
    for (int c = 0; c < 24; ++c) nb[c] = x(r, 6 + c);
    auto e = relu(dense("encoder", nb));
    std::vector<double> cat = own;
    cat.insert(cat.end(), e.begin(), e.end());
    auto h1 = relu(dense("fc1", cat));
    auto h2 = relu(dense("fc2", h1));
    auto logits = dense("policy", h2);
    auto value = dense("value", h2);
    for (int k = 0; k < 3; ++k) CHECK(out(r, k) == doctest::Approx(logits[k]).epsilon(1e-4));
    CHECK(out(r, 3) == doctest::Approx(value[0]).epsilon(1e-4));
  }
  fs::remove_all(d);
}

TEST_CASE("attention encoder: 1 thread = 2 threads bitwise, resume checks the encoder, export reproduces airlane") {
  auto config = [](int threads) {
    auto c = small_config(2);
    c.encoder = "attention";
    c.scenario_patch["neighbours"] = 6;
    c.heads = 2;
    c.head_dim = 8;
    c.enc_dim = 16;
    c.threads = threads;
    return c;
  };
  std::string a = tmpdir("att1"), b = tmpdir("att2");
  REQUIRE(train::run_training(config(1), a, false, true).exit_code == 0);
  REQUIRE(train::run_training(config(2), b, false, true).exit_code == 0);
  auto ck = train::load_checkpoint(a + "/ckpt_last.bin");
  CHECK(ck.live_params == train::load_checkpoint(b + "/ckpt_last.bin").live_params);
  CHECK(ck.meta.shape.encoder == train::Encoder::kAttention);
  CHECK(ck.meta.shape.nb == 6 * 8);
  CHECK(ck.meta.scenario["neighbours"] == 6);

  // a paper-encoder run cannot resume or warm-start from it
  auto paper = small_config(3);
  paper.init = a + "/ckpt_last.bin";
  std::string msg = training_error(paper, tmpdir("att3"));
  CHECK(msg.find("--init: its network is attention encoder (2 x 8 heads), 6 + 48 inputs") != std::string::npos);

  // the exported tensors, as the README's PyTorch module uses them, give airlane's outputs
  train::export_safetensors(a + "/ckpt_last.bin", a + "/p.safetensors");
  Exported ex = read_export(a + "/p.safetensors");
  const nlohmann::json& h = ex.header;
  CHECK(h["__metadata__"]["encoder"] == "attention");
  CHECK(h["__metadata__"]["heads"] == "2");
  CHECK(h["attn.key.weight"]["shape"] == nlohmann::json::array({16, 16}));
  CHECK(!h.contains("attn.key.bias"));
  auto tensor = [&](const char* name) { return ex.tensor(name); };
  auto we = tensor("attn.embed.weight"), be = tensor("attn.embed.bias"), wq = tensor("attn.query.weight"),
       bq = tensor("attn.query.bias"), wk = tensor("attn.key.weight"), wv = tensor("attn.value.weight"),
       w1 = tensor("fc1.weight"), b1 = tensor("fc1.bias"), w2 = tensor("fc2.weight"), b2 = tensor("fc2.bias"),
       wp = tensor("policy.weight"), bp = tensor("policy.bias"), wval = tensor("value.weight"),
       bval = tensor("value.bias");
  auto lp = train::load_policy(a + "/p.safetensors", 1);
  REQUIRE(lp.policy->shape().encoder == train::Encoder::kAttention);
  const int N = 6, I = 6 + 8 * N;
  train::MatX<float> x(5, I), out(5, 4);
  for (int r = 0; r < 5; ++r)
    for (int c = 0; c < I; ++c) x(r, c) = float(std::sin(r * 31 + c));
  for (int c = 6; c < I; ++c) x(0, c) = 0;          // sample 0: no neighbour
  for (int c = 6 + 8 * 4; c < I; ++c) x(2, c) = 0;  // sample 2: the last two missing
  lp.policy->infer(x, 5, out);
  for (int r = 0; r < 5; ++r) {
    std::vector<double> own(6);
    for (int c = 0; c < 6; ++c) own[c] = x(r, c);
    auto q = linear(wq, &bq, own, 16);
    std::vector<std::vector<double>> k, v;
    std::vector<bool> real;
    for (int j = 0; j < N; ++j) {
      std::vector<double> xj(8);
      for (int c = 0; c < 8; ++c) xj[c] = x(r, 6 + 8 * j + c);
      auto hj = relu(linear(we, &be, xj, 16));
      k.push_back(linear(wk, nullptr, hj, 16));
      v.push_back(linear(wv, nullptr, hj, 16));
      real.push_back(xj[1] > 0);
    }
    std::vector<double> att(16, 0.0);
    for (int hd = 0; hd < 2; ++hd) {
      std::vector<double> sc(N, -1e300);
      double top = -1e300, sum = 0;
      for (int j = 0; j < N; ++j) {
        if (!real[j]) continue;
        double d = 0;
        for (int c = 0; c < 8; ++c) d += q[hd * 8 + c] * k[j][hd * 8 + c];
        sc[j] = d / std::sqrt(8.0);
        top = std::max(top, sc[j]);
      }
      for (int j = 0; j < N; ++j) sum += real[j] ? std::exp(sc[j] - top) : 0.0;
      for (int j = 0; j < N; ++j)
        for (int c = 0; c < 8; ++c) att[hd * 8 + c] += real[j] ? std::exp(sc[j] - top) / sum * v[j][hd * 8 + c] : 0.0;
    }
    std::vector<double> cat = own;
    cat.insert(cat.end(), att.begin(), att.end());
    auto h1 = relu(linear(w1, &b1, cat, 256));
    auto h2 = relu(linear(w2, &b2, h1, 256));
    auto logits = linear(wp, &bp, h2, 3);
    auto value = linear(wval, &bval, h2, 1);
    for (int c = 0; c < 3; ++c) CHECK(out(r, c) == doctest::Approx(logits[c]).epsilon(1e-4));
    CHECK(out(r, 3) == doctest::Approx(value[0]).epsilon(1e-4));
  }
  fs::remove_all(a);
  fs::remove_all(b);
}

TEST_CASE("observe_envelope: an 8-feature ownship in the checkpoint and the export; evaluation observes with it") {
  auto c = small_config(1);
  c.scenario_patch["observe_envelope"] = true;
  std::string a = tmpdir("env1");
  REQUIRE(train::run_training(c, a, false, true).exit_code == 0);
  auto ck = train::load_checkpoint(a + "/ckpt_last.bin");
  CHECK(ck.meta.shape.own == core::Sector::kOwnFeatures + core::Sector::kEnvelopeFeatures);
  CHECK(ck.meta.scenario["observe_envelope"] == true);
  core::Scenario seen = train::observed_by(core::load_scenario("case1"), ck.meta.shape);
  CHECK(seen.observe_envelope);
  CHECK(core::build_sector(seen).n_obs == ck.meta.shape.inputs());
  CHECK_FALSE(train::observed_by(seen, train::NetShape{}).observe_envelope);
  train::export_safetensors(a + "/ckpt_last.bin", a + "/p.safetensors");
  CHECK(train::load_policy(a + "/p.safetensors", 1).policy->shape().own == ck.meta.shape.own);
  // a 7-feature ownship is no network of this program
  train::NetShape odd;
  odd.own = 7;
  CHECK(train::shape_problem(odd).find("expected own 6 or 8") == 0);
  fs::remove_all(a);
}

TEST_CASE(
    "timing observation: the checkpoint and the export record it, evaluation observes with it, init refuses a mix") {
  auto c = small_config(2);
  c.scenario_patch["observation"] = "timing";
  std::string a = tmpdir("tim1");
  REQUIRE(train::run_training(c, a, false, true).exit_code == 0);
  auto ck = train::load_checkpoint(a + "/ckpt_last.bin");
  CHECK(ck.meta.shape.observation == core::Observation::kTiming);
  CHECK(ck.meta.scenario["observation"] == "timing");
  CHECK(ck.meta.obs_scales.time_s == core::Sector::kTimeScaleS);
  CHECK(ck.meta.obs_scales.gap_s == core::Sector::kGapScaleS);
  // what eval, sim and capacity build from a built-in sector for this policy
  core::Scenario seen = train::observed_by(core::load_scenario("case1"), ck.meta.shape);
  CHECK(seen.observation == core::Observation::kTiming);
  CHECK(train::observed_by(seen, train::NetShape{}).observation == core::Observation::kPaper);

  train::export_safetensors(a + "/ckpt_last.bin", a + "/p.safetensors");
  CHECK(read_export(a + "/p.safetensors").header["__metadata__"]["observation"] == "timing");
  CHECK(train::load_policy(a + "/p.safetensors", 1).policy->shape().observation == core::Observation::kTiming);

  auto paper = small_config(1);
  paper.init = a + "/ckpt_last.bin";
  std::string msg = training_error(paper, tmpdir("tim2"));
  CHECK(msg.find("(timing observation)") != std::string::npos);
  CHECK(msg.find("(paper observation)") != std::string::npos);

  // a bad value names the patch and the field
  train::TrainConfig bad = train::preset_config("mlp");
  train::apply_config(bad, nlohmann::json{{"observation", "eta"}}, "cfg.json");  // a pre-issue-27 key: into the patch
  CHECK(bad.scenario_patch == nlohmann::json{{"observation", "eta"}});
  CHECK_THROWS_WITH_AS(
      train::training_scenarios(bad, 0),
      doctest::Contains("scenario_patch (over case1): observation: expected \"paper\" or \"timing\", got \"eta\""),
      core::InputError);
  fs::remove_all(a);
}

TEST_CASE(
    "presets are the experiment files: default = timing = the mlp preset plus attention, the timing patch, bf16") {
  train::TrainConfig d = train::preset_config("mlp"), t = train::preset_config("timing");
  train::TrainConfig def = train::preset_config("default");
  CHECK(def.preset == "default");
  def.preset = "timing";
  CHECK(train::config_to_json(def) == train::config_to_json(t));
  CHECK(train::config_to_json(d) == train::config_to_json(train::TrainConfig{}));  // mlp: the struct's defaults
  CHECK(d.encoder == "paper");
  CHECK(d.scenario_patch.empty());
  CHECK(t.preset == "timing");
  CHECK(t.encoder == "attention");
  CHECK(t.scenario_patch ==
        nlohmann::json::parse(R"({"neighbours": 8, "observation": "timing", "reward": {"delay_per_s": 0.001}})"));
  CHECK(t.precision == "bf16");
  CHECK(t.lr == d.lr);
  CHECK(t.envs == d.envs);
  train::TrainConfig p = train::preset_config("paper");
  CHECK(p.envs == 5);
  CHECK(p.horizon == 400);
  CHECK(p.update.lambda == 1.0f);
  CHECK(p.lr == 1e-4f);
  CHECK(p.param_ema == 0.0f);
  CHECK(p.encoder == "paper");
  // what the sectors train on: the patch over the scenario
  core::Scenario s = train::training_scenarios(t, 0)[0];
  CHECK(s.neighbours == 8);
  CHECK(s.observation == core::Observation::kTiming);
  CHECK(s.reward_delay_per_s == 0.001);
  CHECK_THROWS_WITH_AS(train::preset_config("fastest"),
                       "--preset: unknown preset \"fastest\" (expected default, timing, mlp or paper)",
                       core::InputError);
}

TEST_CASE("settings: the patch merges, 0 means 0, --set reaches one key of it, old files read in today's terms") {
  train::TrainConfig c = train::preset_config("default");
  // a file's patch merges into the preset's; null removes a key; 0 is a value like any other
  train::apply_config(
      c,
      nlohmann::json::parse(R"({"scenario_patch": {"reward": {"delay_per_s": 0, "los_nm": 4}, "neighbours": null}})"),
      "exp.json");
  CHECK(c.scenario_patch ==
        nlohmann::json::parse(R"({"observation": "timing", "reward": {"delay_per_s": 0, "los_nm": 4}})"));
  core::Scenario s = train::training_scenarios(c, 0)[0];
  CHECK(s.reward_delay_per_s == 0);
  CHECK(s.reward_los_nm == 4);
  CHECK(s.neighbours == 3);  // case1's own
  train::apply_setting(c, "scenario_patch.reward.los_nm", "5", "--set scenario_patch.reward.los_nm");
  CHECK(c.scenario_patch["reward"]["los_nm"] == 5);
  CHECK(c.scenario_patch["reward"]["delay_per_s"] == 0);
  // a number-looking value of a string key stays a string; a bad one names the flag and the key
  train::apply_setting(c, "init", "7", "--init");
  CHECK(c.init == "7");
  CHECK_THROWS_WITH_AS(train::apply_setting(c, "envs", "-4", "--envs"),
                       "--envs: envs: expected a non-negative number, got -4", core::InputError);
  CHECK_THROWS_WITH_AS(train::apply_setting(c, "envz", "4", "--set envz"), "--set envz: envz: unknown field",
                       core::InputError);
  CHECK_THROWS_WITH_AS(train::apply_setting(c, "scenario_patch", "3", "--scenario-patch"),
                       "--scenario-patch: scenario_patch: expected a JSON object, got 3", core::InputError);
  // a patch the scenario refuses names the patch, the sector and the field
  train::TrainConfig far = train::preset_config("mlp");
  far.scenario_patch["reward"] = {{"los_nm", 12}};
  CHECK_THROWS_WITH_AS(train::training_scenarios(far, 0),
                       doctest::Contains("scenario_patch (over case1): reward.outer_nm"), core::InputError);
  // RUN/config.json of a run before issue 27: the selection keys renamed, the overrides (0 = the
  // scenario's) into the patch
  train::TrainConfig old;
  train::apply_config(old, nlohmann::json::parse(R"({"eval_every": 7, "eval_episodes": 33, "reward_delay_per_s": 0.001,
      "reward_los_nm": 0, "neighbours": 8, "observation": "", "reward_fuel_per_kg": 0, "reward_per_advisory": 0})"),
                      "old.json");
  CHECK(old.select_every == 7);
  CHECK(old.select_episodes == 33);
  CHECK(old.eval_episodes == 0);
  CHECK(old.scenario_patch == nlohmann::json::parse(R"({"neighbours": 8, "reward": {"delay_per_s": 0.001}})"));
  // the saved form reads back to the same settings
  train::TrainConfig back;
  train::apply_config(back, train::config_to_json(c), "config.json");
  CHECK(train::config_to_json(back) == train::config_to_json(c));
}
