#include "core/threads.hpp"

#include <omp.h>
#include <pthread.h>
#include <sched.h>
#include <unistd.h>

#include <cstdlib>
#include <string>
#include <vector>

namespace airlane::core {

namespace {

bool user_binds() {
  return std::getenv("OMP_PROC_BIND") || std::getenv("OMP_PLACES") || std::getenv("GOMP_CPU_AFFINITY");
}

}  // namespace

void ensure_passive_waiting(char** argv) {
  if (std::getenv("OMP_WAIT_POLICY") || std::getenv("GOMP_SPINCOUNT")) return;
  if (setenv("OMP_WAIT_POLICY", "passive", 1) != 0) return;
  if (user_binds()) {
    // libgomp has already bound this thread to the first place; the program exec'd again would
    // inherit that one place as its whole mask. Give it back the union of the places.
    cpu_set_t all;
    CPU_ZERO(&all);
    for (int p = 0; p < omp_get_num_places(); ++p) {
      std::vector<int> ids(std::size_t(omp_get_place_num_procs(p)));
      omp_get_place_proc_ids(p, ids.data());
      for (int c : ids) CPU_SET(c, &all);
    }
    if (CPU_COUNT(&all) > 0) sched_setaffinity(0, sizeof all, &all);
  }
  execv("/proc/self/exe", argv);
  // exec failed (no /proc): the program runs on with libgomp's default
}

const char* omp_wait_policy() {
  static std::string s;
  const char* w = std::getenv("OMP_WAIT_POLICY");
  const char* c = std::getenv("GOMP_SPINCOUNT");
  if (w)
    s = w;
  else if (c)
    s = std::string("spin ") + c;
  else
    s = "default";
  return s.c_str();
}

int spread_threads(int threads) {
  // --threads bounds every parallel region of the command, not only the step's (the shields and
  // the rule spread their instances over omp_get_max_threads())
  if (threads > 0) omp_set_num_threads(threads);
  if (threads <= 0) threads = omp_get_max_threads();
  if (threads < 2 || user_binds()) return 0;
  cpu_set_t mask;
  if (sched_getaffinity(0, sizeof mask, &mask) != 0) return 0;
  std::vector<int> cpus;
  for (int c = 0; c < CPU_SETSIZE; ++c)
    if (CPU_ISSET(c, &mask)) cpus.push_back(c);
  if (threads != int(cpus.size())) return 0;
  int pinned = 0;
  // libgomp keeps these threads for the program's later teams, member k of a team on pool thread k
#pragma omp parallel num_threads(threads) reduction(+ : pinned)
  {
    cpu_set_t one;
    CPU_ZERO(&one);
    CPU_SET(cpus[std::size_t(omp_get_thread_num())], &one);
    pinned += pthread_setaffinity_np(pthread_self(), sizeof one, &one) == 0;
  }
  return pinned;
}

int ThreadTuner::next(int max) {
  if (max != max_) {
    max_ = max < 1 ? 1 : max, cur_ = max_, phase_ = Phase::kSteady, interval_ = left_ = kFirstProbe;
    idle_avg_ = 0, n_steady_ = 0;
    score_[0] = score_[1] = 1;
  }
  // a quiet machine never probes: nothing to gain at max, and a probe costs
  if (max_ > 1 && phase_ == Phase::kSteady && left_ == 0 && (cur_ < max_ || idle_avg_ > kIdleBusy)) {
    dir_ = cur_ == 1 ? 1 : cur_ == max_ ? -1 : -dir_;  // alternate between fewer and more where both exist
    phase_ = Phase::kProbe, left_ = kRun, sum_probe_ = 0, sum_before_ = 0;
    for (double t : recent_) sum_before_ += t;
  }
  running_ = phase_ == Phase::kProbe ? cur_ + dir_ : cur_;
  return running_;
}

void ThreadTuner::record(double seconds, double idle) {
  if (running_ > 1) idle_avg_ += (idle - idle_avg_) * kIdleWeight;  // one thread never waits for another
  switch (phase_) {
    case Phase::kSteady:
      recent_[std::size_t(n_steady_++ % kRun)] = seconds;  // the last kRun, for the next probe
      if (left_ > 0) --left_;
      break;
    case Phase::kProbe:
      sum_probe_ += seconds;
      if (--left_ == 0) phase_ = Phase::kAfter, left_ = kRun, sum_after_ = 0;
      break;
    case Phase::kAfter: {
      sum_after_ += seconds;
      if (--left_ > 0) break;
      // the runs either side bracket the probe, so a trend (a sector filling up) cancels. (Not the
      // faster of the two: with a core busy, the long steps of a team of two are rare stalls, and
      // the faster run is the one that missed them.)
      const double ref = 0.5 * (sum_before_ + sum_after_);
      double& score = score_[dir_ > 0];
      score = 0.5 * score + 0.5 * (ref > 0 ? sum_probe_ / ref : 1.0);
      if (score < kSwitchBelow) {
        cur_ += dir_;
        score_[0] = score_[1] = 1;
        interval_ = kFirstProbe;  // the best count moved: look again soon
      } else {
        interval_ = interval_ * 2 < kProbeEvery ? interval_ * 2 : kProbeEvery;
      }
      phase_ = Phase::kSteady, left_ = interval_;
      break;
    }
  }
}

}  // namespace airlane::core
