// Baseline controllers (hold, random, rule): what the learned policy has to beat.
#pragma once
#include <cstdint>
#include <string>

#include "core/batch.hpp"
#include "core/sector.hpp"

namespace airlane::kernels {

using core::BatchState;
using core::Sector;

// the actions of every agent (paper 3.1): the commanded speed becomes minimum cruise, stays the
// speed flown now, or becomes maximum cruise
enum class Action : int32_t { kSlow = 0, kHold = 1, kFast = 2 };

enum class Baseline { kHold, kRandom, kRule };
Baseline parse_baseline(const std::string& name);  // "hold" | "random" | "rule"; throws core::InputError

struct RuleParams {
  // the gap the rule keeps: the pair's minimum + margin_nm x (that minimum / 3 nm), so 5 nm for
  // the paper's 3 nm, in proportion for other minima (0.5 nm for a 0.3 nm helicopter pair)
  double margin_nm = 2.0;
  double lookahead_s = 120.0;  // horizon for the in-trail closure check
  double deadband_kt = 6.0;    // "resume": back to the initial speed within this band
};

// actions (n_slot x n_env_pad) for every slot of every instance; free slots get 1 (hold)
void baseline_actions(const BatchState& b, const Sector& sec, Baseline which, int32_t* actions,
                      const RuleParams& rp = {});

// the shields (runtime assurance) a controller can fly behind (docs/model.md, "Shield"):
//   rule: where the rule's conflict test says an aircraft must yield at a conflict point (first
//         come, first served by ETA; the predicted spacing below the separation plus the margin),
//         an action that does not slow it becomes the rule's slow-down;
//   cpa:  each aircraft's closest approach to every other over a look-ahead, flying the advisory
//         (to its speed at the acceleration limit) against the others flying theirs (judged in
//         slot order, each replacement seen by the later judged) where pilots follow every
//         advisory, at their speeds now where they may not; where it comes below the pair's
//         minimum plus the margin, the action of the three with the largest predicted closest
//         approach (in units of each pair's need) replaces it.
// Each returns how many actions it replaced. The rule and both shields spread the instances over
// the OpenMP threads (omp_get_max_threads()); each instance's actions do not depend on how many.
enum class Shield { kRule, kCpa };
Shield parse_shield(const std::string& name, const std::string& field);  // "rule" | "cpa"; InputError names field
const char* shield_name(Shield s);
int shield_actions(const BatchState& b, const Sector& sec, int32_t* actions, const RuleParams& rp = {});
struct CpaParams {
  double margin_nm = 1.0;    // for a 3 nm pair, in proportion for other minima (as the rule's)
  double horizon_s = 240.0;  // look-ahead (both chosen on held-out seed 7: docs/model.md, "Shield")
  double sample_s = 6.0;     // the paths are sampled this often, the closest approach exact between samples
};
int cpa_shield_actions(const BatchState& b, const Sector& sec, int32_t* actions, const CpaParams& cp = {});
int shield_actions(Shield s, const BatchState& b, const Sector& sec, int32_t* actions);

// random actions keyed by (seed, instance, episode, decision step): 20 base-3 digits per
// 32-bit Philox word
void random_actions(const BatchState& b, const Sector& sec, int32_t* actions);

}  // namespace airlane::kernels
