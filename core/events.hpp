// Rare, per-lane events (spawn, departure, loss of separation). Both kernel variants detect
// them with vector compares and then call these same scalar functions, so they cannot diverge.
#pragma once
#include "core/batch.hpp"

namespace airlane::core {

// due spawns of route r in instance e at the current sub-step (time sub_index * substep_s)
void spawn_due(BatchState& b, const Sector& sec, int e, int r);
// aircraft in slot s of instance e leaves (exit, or removed after a LOS)
void depart(BatchState& b, const Sector& sec, int s, int e, bool removed);
// slots i < j of instance e are closer than the separation minimum at this sub-step
void on_los(BatchState& b, const Sector& sec, int i, int j, int e);
// squared distance from slot s to the closest other aircraft of instance e (inf if none); aircraft
// pending removal still count
float closest_d2(const BatchState& b, int s, int e);
// the paper's reward for a closest distance d [nm]
float reward_of_distance(const Sector& sec, float d_nm);

}  // namespace airlane::core
