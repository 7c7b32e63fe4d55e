// The HTML radar replay of one episode (instance 0 of a batch): a recorder fed after every step,
// and the self-contained page built from what it recorded. Used by `airlane render` and by the
// Python ParallelEnv.render().
#pragma once
#include <cstdint>
#include <string>

#include <nlohmann/json.hpp>

#include "core/batch.hpp"
#include "core/sector.hpp"

namespace airlane::output {

class ReplayRecorder {
 public:
  explicit ReplayRecorder(const core::Sector& sec) : sec_(sec) {}
  // the first frame: the batch right after init/reset
  void start(const core::BatchState& b);
  // after each step: the actions flown and LOS of the step go on the frame it started from; the
  // recording ends with the episode of instance 0
  void on_step(const core::BatchState& b, const int32_t* actions);
  const nlohmann::json& frames() const { return frames_; }
  bool finished() const { return finished_; }
  double end_s() const;
  // the self-contained page (output/assets/render.html with the data filled in)
  std::string html(const std::string& controller, uint64_t seed) const;

 private:
  nlohmann::json aircraft(const core::BatchState& b) const;
  const core::Sector& sec_;
  nlohmann::json frames_ = nlohmann::json::array();
  bool finished_ = false;
};

}  // namespace airlane::output
