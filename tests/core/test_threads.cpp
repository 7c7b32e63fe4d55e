// core/threads.hpp: thread k on the k-th CPU when a team fills the mask; the user's binding kept
#include <doctest/doctest.h>
#include <omp.h>
#include <pthread.h>
#include <sched.h>
#include <unistd.h>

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
