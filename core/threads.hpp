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

}  // namespace airlane::core
