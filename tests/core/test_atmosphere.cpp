#include <doctest/doctest.h>

#include <initializer_list>

#include "core/atmosphere.hpp"

using namespace airlane::core;

TEST_CASE("ISA CAS -> TAS at FL250 matches BlueSky (REFERENCE.md 4)") {
  CHECK(cas_to_tas_kt(140, 250) == doctest::Approx(207.245).epsilon(2e-6));
  CHECK(cas_to_tas_kt(280, 250) == doctest::Approx(404.530).epsilon(2e-6));
  CHECK(cas_to_tas_kt(349, 250) == doctest::Approx(496.474).epsilon(2e-6));
  CHECK(mach_of_tas_kt(cas_to_tas_kt(140, 250), 250) == doctest::Approx(0.3443).epsilon(1e-4));
  CHECK(mach_of_tas_kt(cas_to_tas_kt(280, 250), 250) == doctest::Approx(0.6720).epsilon(1e-4));
  CHECK(mach_of_tas_kt(cas_to_tas_kt(349, 250), 250) == doctest::Approx(0.8248).epsilon(1e-4));
}

TEST_CASE("TAS -> CAS inverts CAS -> TAS; CAS equals TAS at sea level") {
  for (double cas : {140.0, 200.0, 280.0, 349.0}) {
    CHECK(tas_to_cas_kt(cas_to_tas_kt(cas, 250), 250) == doctest::Approx(cas).epsilon(1e-10));
  }
  CHECK(cas_to_tas_kt(250, 0) == doctest::Approx(250).epsilon(1e-9));
}
