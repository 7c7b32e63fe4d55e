// core/threads.hpp: thread k on the k-th CPU when a team fills the mask; the user's binding kept
#include <doctest/doctest.h>
#include <omp.h>
#include <pthread.h>
#include <sched.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <cstdlib>
#include <string>
#include <vector>

#include "core/threads.hpp"

using namespace airlane::core;

namespace {

std::vector<int> cpus_of(const cpu_set_t& s) {
  std::vector<int> out;
  for (int c = 0; c < CPU_SETSIZE; ++c)
    if (CPU_ISSET(c, &s)) out.push_back(c);
  return out;
}

}  // namespace

TEST_CASE("spread_threads pins OpenMP thread k to the k-th CPU only when the team fills the mask") {
  if (std::getenv("OMP_PROC_BIND") || std::getenv("OMP_PLACES")) {
    CHECK(spread_threads(0) == 0);  // the user's binding wins
    return;
  }
  cpu_set_t mask;
  REQUIRE(sched_getaffinity(0, sizeof mask, &mask) == 0);
  const std::vector<int> cpus = cpus_of(mask);
  const int n = int(cpus.size());
  const int before = omp_get_max_threads();
  CHECK(spread_threads(1) == 0);
  CHECK(omp_get_max_threads() == 1);  // --threads 1 bounds every later parallel region too
  CHECK(spread_threads(n + 1) == 0);
  CHECK(omp_get_max_threads() == n + 1);
  omp_set_num_threads(before);
  if (n < 2) return;  // one CPU: nothing to spread
  REQUIRE(spread_threads(n) == n);
  std::vector<std::vector<int>> seen(cpus.size());
#pragma omp parallel num_threads(n)
  {
    cpu_set_t mine;
    pthread_getaffinity_np(pthread_self(), sizeof mine, &mine);
    seen[std::size_t(omp_get_thread_num())] = cpus_of(mine);
  }
  for (int k = 0; k < n; ++k) CHECK(seen[std::size_t(k)] == std::vector<int>{cpus[std::size_t(k)]});
    // the later tests of this binary run unpinned again
#pragma omp parallel num_threads(n)
  pthread_setaffinity_np(pthread_self(), sizeof mask, &mask);
  omp_set_num_threads(before);
}

TEST_CASE("under OMP_PROC_BIND the exec for passive waiting keeps every CPU as a place") {
  // libgomp binds the first thread before main; the program exec'd again used to inherit that one
  // CPU as its whole mask (tests/CMakeLists.txt runs this binary once more with OMP_PLACES=threads:
  // one place per CPU on libgomp and libomp alike; libomp sees this VM's two CPUs as one core)
  if (!std::getenv("OMP_PLACES")) return;
  const long online = sysconf(_SC_NPROCESSORS_ONLN);
  if (online < 2) return;
  CHECK(std::string(omp_wait_policy()) == "passive");
  CHECK(omp_get_num_places() == online);
}

namespace {

// a tuner and the calls it ran at each count (index = threads)
struct Tuned {
  ThreadTuner tuner;
  std::array<int64_t, 5> calls{};
};

// runs `calls` calls of a loop whose time at t threads is cost(t, call), as the step does; with
// `busy`, a team of more than one thread idles a quarter of the call (one core taken)
template <class Cost>
void drive(Tuned& d, int max, int calls, bool busy, Cost cost) {
  for (int c = 0; c < calls; ++c) {
    const int t = d.tuner.next(max);
    REQUIRE(t >= 1);
    REQUIRE(t <= max);
    ++d.calls[std::size_t(t)];
    d.tuner.record(cost(t, c), busy && t > 1 ? 0.25 : 0.02);
  }
}

}  // namespace

TEST_CASE("the step's thread tuner never probes on a quiet machine") {
  Tuned d;
  // even where one thread would be faster (a sector just reset): the team idles 2 %
  drive(d, 2, 3000, false, [](int t, int) { return t == 2 ? 1.2 : 1.0; });
  CHECK(d.calls[1] == 0);
  CHECK(d.calls[2] == 3000);
}

TEST_CASE("with its threads idle, the tuner keeps the most threads when they are faster, probing one fewer") {
  Tuned d;
  const int n = 5000;
  // a sector filling up: the time grows 10x over the run, 2 threads 1.19x faster (half a core taken)
  drive(d, 2, n, true, [&](int t, int c) {
    CHECK(d.tuner.current() == 2);
    return (1.0 + 0.0018 * c) * (t == 2 ? 1.0 : 1.19);
  });
  CHECK(d.calls[1] > 0);
  CHECK(d.calls[1] + d.calls[2] == n);
  // 3 % of the calls probe at one thread: at 1.19x the time, 0.6 % of the run
  CHECK(double(d.calls[1]) / n < 0.04);
}

TEST_CASE("the step's thread tuner moves to one thread when that is faster, and back when the load goes") {
  Tuned d;
  // one core busy: 2 threads take 1.2x one thread's time (the join waits for the shared core)
  auto busy = [](int t, int) { return t == 2 ? 1.2e-3 : 1.0e-3; };
  // the idle share's running mean passes kIdleBusy after about 21 calls; the first probe (score
  // 0.5 + 0.5 / 1.2 = 0.917 < 0.95) moves it
  drive(d, 2, 21 + ThreadTuner::kFirstProbe + 2 * ThreadTuner::kRun, true, busy);
  CHECK(d.tuner.current() == 1);
  drive(d, 2, 2000, true, busy);
  CHECK(d.tuner.current() == 1);
  CHECK(d.calls[1] > 1900);
  // the other process ends: 2 threads are faster again. The running mean remembers the busy
  // probes (1.2), so the second probe at 2 moves it back
  auto quiet = [](int t, int) { return t == 2 ? 0.84e-3 : 1.0e-3; };
  drive(d, 2, 2 * (ThreadTuner::kProbeEvery + 2 * ThreadTuner::kRun) + ThreadTuner::kRun, false, quiet);
  CHECK(d.tuner.current() == 2);
  // and once the idle share's mean has decayed, quiet at the most threads, it stops probing
  drive(d, 2, 500, false, quiet);
  const int64_t ones = d.calls[1];
  drive(d, 2, 1000, false, quiet);
  CHECK(d.calls[1] == ones);
}

TEST_CASE("one noisy probe run does not move the thread tuner; a new bound starts it over") {
  Tuned d;
  int probes = 0;
  // 2 threads faster, but the first probe run at 1 thread happens to come out 8 % faster
  drive(d, 2, 400, true, [&](int t, int) {
    CHECK(d.tuner.current() == 2);
    if (t == 1 && probes++ < ThreadTuner::kRun) return 0.92;
    return t == 2 ? 1.0 : 1.19;
  });
  CHECK(probes > ThreadTuner::kRun);  // it probed again after the noisy run
  // a larger bound: starts at it, and climbs down one at a time to the fastest count (3 of 4)
  d.calls = {};
  drive(d, 4, 1, true, [](int, int) { return 1.3; });
  CHECK(d.calls[4] == 1);
  drive(d, 4, 2999, true, [](int t, int) { return t == 3 ? 1.0 : t == 4 ? 1.3 : 1.0 + 0.5 * (3 - t); });
  CHECK(d.tuner.current() == 3);
  CHECK(d.calls[3] > 2500);
}
