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

// the shield (runtime assurance): where the rule's conflict test says an aircraft must yield at a
// conflict point (first come, first served by ETA; the predicted spacing below the separation plus
// the margin), an action that does not slow it is replaced by the rule's slow-down. Returns how
// many actions it replaced.
int shield_actions(const BatchState& b, const Sector& sec, int32_t* actions, const RuleParams& rp = {});

// random actions keyed by (seed, instance, episode, decision step): 20 base-3 digits per
// 32-bit Philox word
void random_actions(const BatchState& b, const Sector& sec, int32_t* actions);

}  // namespace airlane::kernels
