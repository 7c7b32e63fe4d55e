// Reward (paper 3.1) of every aircraft that acted and stayed, from its closest distance at the
// end of the step (reward_lane, the one definition, also scores departures).
#include <cmath>

#include "kernels/block.hpp"
#include "kernels/events.hpp"
#include "kernels/rules.hpp"

namespace airlane::kernels {

namespace {

using core::BatchState;
using core::Sector;

template <class T>
void reward_t(BatchState& b, const Sector& sec, Block blk) {
  const core::Scenario& sc = sec.scenario;
  const T one(1.0f), zero(0.0f);
  const auto& dist = sc.closest_over == core::ClosestOver::kAll ? b.closest : b.closest_nb;
  for (int s = 0; s < b.n_slot; ++s) {
    for (int e = blk.e0; e < blk.e1; e += kW<T>) {
      std::size_t i = b.slot_index(s, e);
      // the aircraft that acted and is still here (departures were scored on leaving)
      auto stayed = mask_and(ld<T>(b.acted, i) == one, ld<T>(b.departed, i) == zero);
      if (!any(stayed)) continue;
      T r = reward_lane(sc, ld<T>(dist, i));
      if (sc.reward_accumulates()) r = r + ld<T>(b.reward, i);  // the cost terms begin_step and kinematics summed
      st<T>(b.reward, i, select(stayed, r, ld<T>(b.reward, i)));
    }
  }
}

}  // namespace

void reward_scalar(BatchState& b, const Sector& sec, Block blk) { reward_t<float>(b, sec, blk); }
void reward_simd(BatchState& b, const Sector& sec, Block blk) { reward_t<VF>(b, sec, blk); }
}  // namespace airlane::kernels
