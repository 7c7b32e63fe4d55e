// Rare, per-lane events of the step (spawn, departure, loss of separation) and the per-instance
// reset. Both kernel variants detect the events with vector compares and then call these same
// scalar functions, so they cannot diverge.
#pragma once
#include "core/batch.hpp"

namespace airlane::kernels {

// allocates for n_env instances (core::allocate_batch) and starts episode 0 of every instance;
// they are instances first_env, first_env + 1, ... of a larger run (their random-draw keys)
void init_batch(core::BatchState& b, const core::Sector& sec, int n_env, uint64_t seed, int first_env = 0);
// starts the next episode of instance e in place (the episode counter must already be set)
void reset_env(core::BatchState& b, const core::Sector& sec, int e);
// due spawns of route r in instance e at the current sub-step (time sub_index * substep_s)
void spawn_due(core::BatchState& b, const core::Sector& sec, int e, int r);
// a mixed fleet's per-slot type fields of lane i (slot * n_env_pad + env) for Sector::kinds[k]
void set_kind(core::BatchState& b, const core::Sector& sec, std::size_t i, int k);
// the aircraft in slot s of instance e leaves (exit, or removed after a LOS)
void depart(core::BatchState& b, const core::Sector& sec, int s, int e, bool removed);
// slots i < j of instance e are closer than the separation minimum at this sub-step
void on_los(core::BatchState& b, const core::Sector& sec, int i, int j, int e);
// the safety watch: slots i < j of instance e are within watch_nm at this sub-step
void on_close(core::BatchState& b, const core::Sector& sec, int i, int j, int e);
// squared distance from slot s to the closest other aircraft of instance e (inf if none); aircraft
// pending removal still count. A mixed fleet measures each pair in units of its own minimum
// (Sector::pair_scale2), as the reward does
float closest_d2(const core::BatchState& b, const core::Sector& sec, int s, int e);

// the uncertain world (core::Uncertainty), per lane; both kernel variants call these
// the episode's levels and wind for instance e (at reset)
void draw_world(core::BatchState& b, const core::Sector& sec, int e);
// the surveillance report of slot s of instance e at this observation (rep_* arrays)
void report_slot(core::BatchState& b, const core::Sector& sec, int s, int e);
// the pilot of slot s of instance e receives an advisory to fly `target_tas` [kt]: ignored with the
// episode's probability, else due after a delay drawn from response_s
void issue_advisory(core::BatchState& b, const core::Sector& sec, int s, int e, float target_tas);

}  // namespace airlane::kernels
