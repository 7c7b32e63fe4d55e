#define DOCTEST_CONFIG_IMPLEMENT
#include <doctest/doctest.h>

#include "core/threads.hpp"

int main(int argc, char** argv) {
  airlane::core::ensure_passive_waiting(argv);  // as the airlane command does (core/threads.hpp)
  return doctest::Context(argc, argv).run();
}
