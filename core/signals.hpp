// SIGINT, SIGTERM and SIGUSR1 (what Ctrl-C, batch schedulers and mpirun send) as a request to stop:
// a long job (training, a safety run) polls caught(), saves what it has and exits 130 / 143. The
// previous handlers come back when the guard goes, also when an exception leaves the job.
#pragma once
#include <csignal>

namespace airlane::core {

class StopSignals {
 public:
  StopSignals();
  ~StopSignals();
  StopSignals(const StopSignals&) = delete;
  StopSignals& operator=(const StopSignals&) = delete;
  // the signal caught since the guard was made (0: none)
  static int caught();

 private:
  struct sigaction old_int_ {
  }, old_term_{}, old_usr1_{};
};

// Every blockable asynchronous signal blocked on the calling thread while the guard lives: one arriving meanwhile
// waits (or goes to another thread) and its handler runs on a stack, not wherever the stack pointer
// happens to point. For code that points rsp elsewhere: oneDNN 2.6's jit gemm kernels point it into
// the heap (oneDNN issue #4845, fixed in 3.11), where a handler's frame overwrites heap memory.
class DeferSignals {
 public:
  DeferSignals();
  ~DeferSignals();
  DeferSignals(const DeferSignals&) = delete;
  DeferSignals& operator=(const DeferSignals&) = delete;

 private:
  sigset_t old_{};
};

// the exit code of a job stopped by `sig`: 128 + the signal (SIGUSR1 counts as SIGTERM)
inline int stop_exit_code(int sig) { return 128 + (sig == SIGUSR1 ? SIGTERM : sig); }

}  // namespace airlane::core
