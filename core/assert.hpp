// Cheap checks of invariants whose violation would corrupt memory. Active in debug builds and in
// the sanitizer build (AIRLANE_CHECKS); compiled out of release builds.
#pragma once
#include <cstdio>
#include <cstdlib>

#if !defined(NDEBUG) || defined(AIRLANE_CHECKS)
#define AIRLANE_ASSERT(cond)                                                                       \
  do {                                                                                             \
    if (!(cond)) {                                                                                 \
      std::fprintf(stderr, "%s:%d: internal invariant violated: %s\n", __FILE__, __LINE__, #cond); \
      std::abort();                                                                                \
    }                                                                                              \
  } while (0)
#else
#define AIRLANE_ASSERT(cond) ((void)0)
#endif
