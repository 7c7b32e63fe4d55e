// How airlane's OpenMP threads wait (docs/reliability.md, "Threads on a busy machine").
//
// libgomp spins at every barrier for a long while before it sleeps (GOMP_SPINCOUNT 300,000 by
// default). When another process holds one of the two cores, the worker that waits for its
// descheduled partner burns its own core, and a 2-thread training ran slower than 1 thread
// (issue 31). airlane therefore runs with OMP_WAIT_POLICY=passive: the waiter sleeps at once.
// libgomp reads the variable once, when it is loaded, before main; so the first thing main does is
// set it and exec the same program again. A user's own OMP_WAIT_POLICY or GOMP_SPINCOUNT wins.
#pragma once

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

}  // namespace airlane::core
