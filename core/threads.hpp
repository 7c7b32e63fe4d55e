// How airlane's OpenMP threads wait (docs/reliability.md, "Threads on a busy machine").
//
// libgomp spins at every barrier for a long while before it sleeps (GOMP_SPINCOUNT 300,000 by
// default). When another process holds one of the two cores, the worker that waits for its
// descheduled partner burns its own core, and a 2-thread training ran slower than 1 thread
// (issue 31). airlane therefore runs with OMP_WAIT_POLICY=passive: the waiter sleeps at once.
// libgomp reads the variable once, when it is loaded, before main; so the first thing main does is
// set it and exec the same program again. A user's own OMP_WAIT_POLICY or GOMP_SPINCOUNT wins.
#pragma once
#include <array>
#include <cstdint>

namespace airlane::core {

// sets OMP_WAIT_POLICY=passive and re-executes argv when neither it nor GOMP_SPINCOUNT is set;
// returns (without exec) when they are set or exec fails
void ensure_passive_waiting(char** argv);
// the wait policy in force: "passive", "active", or "spin N" / "default"
const char* omp_wait_policy();

// Passive waiting is not enough on its own. When a woken thread finds both cores busy, Linux
// queues it on its waker's core (wake-affine): with one core taken by another process, both
// OpenMP threads shared the other, and 2 threads ran no faster than 1. So a command that runs
// one thread per CPU of its mask pins thread k to the k-th CPU; the dynamic schedules then let the
// thread with a core of its own take more of the work. Nothing is pinned for fewer threads (two
// one-thread processes must not share CPU 0) or when the user binds (OMP_PROC_BIND, OMP_PLACES,
// GOMP_CPU_AFFINITY). threads as --threads gives it (0: omp_get_max_threads()); a positive count also
// becomes every later parallel region's (omp_set_num_threads). Returns the threads pinned.
int spread_threads(int threads);

// Pinning and passive waiting still leave the join: with one core taken, a team of two waits at the
// end of every step for the thread that shares that core with the other process, and once the step
// got fast (a few ms at 4096 instances) that wait made 2 threads 0.84x one (issue 31). So a loop
// that runs again and again (the batch step) asks a tuner how many of its `max` threads to run.
// While the team's threads idle more than kIdleBusy of their time (a running mean over calls of
// waking late and waiting at the join, which is what another process on a core causes: a team of
// two at 4096 instances idles 1-3 % quiet, 7 % while a sector fills from reset, 22 % with a core
// taken; a quiet machine is never probed) or it runs fewer than `max`, it now and then runs kRun
// calls with one thread fewer or more than now, compares their time with the mean of the kRun calls
// either side (a trend, a sector filling up, cancels), and moves when the probes say the other
// count is faster than kSwitchBelow x (a running mean over probes: one noisy run does not move it,
// a change of load does within two). The probes come kFirstProbe calls after a start or a move,
// then twice as far apart after each, up to kProbeEvery. Which count runs never changes a result (a
// block's result does not depend on its thread), only the time.
class ThreadTuner {
 public:
  static constexpr int kFirstProbe = 8, kProbeEvery = 256, kRun = 8;
  static constexpr double kSwitchBelow = 0.95, kIdleBusy = 0.12, kIdleWeight = 1.0 / 32;
  // the threads for the next call, 1..max (a new max starts over at max)
  int next(int max);
  // that call's wall time, and the share of its threads' time they were not working
  void record(double seconds, double idle);
  int running() const { return running_; }  // the count of the last call
  int current() const { return cur_; }      // the count between probes

 private:
  enum class Phase { kSteady, kProbe, kAfter };
  Phase phase_ = Phase::kSteady;
  int max_ = 0, cur_ = 0, running_ = 0, dir_ = -1;
  int left_ = 0;         // calls left in this phase (kSteady: before the next probe)
  int interval_ = 0;     // steady calls between two probes
  double idle_avg_ = 0;  // running mean of the idle share of the calls with more than one thread
  double sum_before_ = 0, sum_probe_ = 0, sum_after_ = 0;
  std::array<double, kRun> recent_{};  // the last steady calls (a ring)
  int64_t n_steady_ = 0;
  double score_[2] = {1, 1};  // running mean of (probe time / its neighbours'), fewer [0] and more [1]
};

}  // namespace airlane::core
