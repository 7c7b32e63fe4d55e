#include "core/threads.hpp"

#include <unistd.h>

#include <cstdlib>
#include <string>

namespace airlane::core {

void ensure_passive_waiting(char** argv) {
  if (std::getenv("OMP_WAIT_POLICY") || std::getenv("GOMP_SPINCOUNT")) return;
  if (setenv("OMP_WAIT_POLICY", "passive", 1) != 0) return;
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

}  // namespace airlane::core
