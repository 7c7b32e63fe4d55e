// Runs whole episodes of a batch with a controller: what `airlane sim`, `eval` and `render` share.
#pragma once
#include <cstdint>
#include <functional>
#include <memory>
#include <vector>

#include "kernels/control.hpp"
#include "kernels/step.hpp"

namespace airlane::kernels {

// picks actions for every slot from the current state (obs, positions, ...)
class Controller {
 public:
  virtual ~Controller() = default;
  virtual void act(const core::BatchState& b, const core::Sector& sec, int32_t* actions) = 0;
};

class BaselineController : public Controller {
 public:
  explicit BaselineController(kernels::Baseline which) : which_(which) {}
  void act(const core::BatchState& b, const core::Sector& sec, int32_t* actions) override {
    kernels::baseline_actions(b, sec, which_, actions);
  }

 private:
  kernels::Baseline which_;
};

// another controller behind a shield (kernels::shield_actions), counting what it does
class ShieldedController : public Controller {
 public:
  ShieldedController(std::unique_ptr<Controller> inner, Shield shield) : inner_(std::move(inner)), shield_(shield) {}
  void act(const core::BatchState& b, const core::Sector& sec, int32_t* actions) override {
    inner_->act(b, sec, actions);
    interventions_ += kernels::shield_actions(shield_, b, sec, actions);
    for (int e = 0; e < b.n_env; ++e) decisions_ += b.n_active[e];
  }
  Controller& inner() { return *inner_; }
  int64_t decisions() const { return decisions_; }          // aircraft-decisions seen
  int64_t interventions() const { return interventions_; }  // actions replaced
  double rate() const { return decisions_ > 0 ? double(interventions_) / double(decisions_) : 0.0; }

 private:
  std::unique_ptr<Controller> inner_;
  Shield shield_;
  int64_t decisions_ = 0, interventions_ = 0;
};

// one aircraft that left: what its flight cost
struct Flight {
  float delay_s;  // flight time - nominal [s] (NaN: removed after a LOS)
  float fuel_kg;  // NaN when its type has no fuel model
  float advisories;
  int32_t kind;  // index into Sector::kinds
};

struct EpisodeRecord {
  int env = 0, episode = 0;  // env: first_env + the batch's instance
  core::EpisodeMetrics m;
  std::vector<int> los_per_cp;      // (n_cp + 1), last = along route
  std::vector<Flight> flights;      // RunOptions::flights: every aircraft that left, in departure order
  std::vector<core::LosEvent> los;  // RunOptions::los_events: every pair that entered LOS, in order
};

struct RunOptions {
  int envs = 64;
  int first_env = 0;  // the instances are first_env, first_env + 1, ... of a larger run
  int episodes = 1;   // per instance
  uint64_t seed = 0;
  int threads = 0;
  Impl impl = Impl::kSimd;
  long max_steps = 200000;  // a guard against a controller that never lets an episode end
  bool flights = true;      // keep every flight's record (EpisodeRecord::flights)
  bool los_events = false;  // keep every LOS pair with its aircraft ids (EpisodeRecord::los)
};

// after each step: the state, the actions just flown
using StepHook = std::function<void(const core::BatchState&, const int32_t*)>;

// the first `episodes` episodes of every instance, ordered by (env, episode)
std::vector<EpisodeRecord> run_episodes(const core::Sector& sec, Controller& ctl, const RunOptions& opt,
                                        const StepHook& hook = {});

}  // namespace airlane::kernels
