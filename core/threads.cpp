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

}  // namespace airlane::core
