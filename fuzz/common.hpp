// What every harness shares: bad input must surface as core::InputError (the commands turn it into a
// message and exit 2). Any other exception escapes the harness, std::terminate aborts, and libFuzzer
// reports the input as a crash; so do sanitizer reports, leaks and inputs slower than -timeout.
#pragma once
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <string>

#include "core/error.hpp"

// a property every accepted input must keep (a round trip, scalar == SIMD): its failure is a crash
#define FUZZ_CHECK(cond, what)                                              \
  do {                                                                      \
    if (!(cond)) {                                                          \
      std::fprintf(stderr, "fuzz property failed: %s (%s)\n", what, #cond); \
      std::abort();                                                         \
    }                                                                       \
  } while (0)

template <class F>
int fuzz_input(F&& body) {
  try {
    body();
  } catch (const airlane::core::InputError& e) {
    // the expected outcome for most inputs: rejected with a message (AIRLANE_FUZZ_VERBOSE=1 prints it)
    static const bool verbose = std::getenv("AIRLANE_FUZZ_VERBOSE") != nullptr;
    if (verbose) std::fprintf(stderr, "rejected: %s\n", e.what());
  }
  return 0;
}
