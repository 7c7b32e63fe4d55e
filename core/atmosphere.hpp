// BlueSky's troposphere (tools/aero.py vatmos) and the compressible CAS <-> TAS conversions
// (vcas2tas / vtas2cas). Double precision, used at set-up and for reporting, never in kernels.
#pragma once
#include <cmath>

namespace airlane::core {

inline constexpr double kKtToMs = 1852.0 / 3600.0;
inline constexpr double kFtToM = 0.3048;
inline constexpr double kRhoSea = 1.225;    // [kg/m^3]
inline constexpr double kPSea = 101325.0;   // [Pa]
inline constexpr double kTSea = 288.15;     // [K]
inline constexpr double kRAir = 287.05287;  // [J/(kg K)]
inline constexpr double kGamma = 1.40;

struct Atmosphere {
  double p_pa, rho, t_k;
};

// troposphere below 11 km; BlueSky's density exponent so that TAS agrees with BlueSky
inline Atmosphere atmosphere_at(double h_m) {
  double t = kTSea - 0.0065 * h_m;
  double rho = kRhoSea * std::pow(t / kTSea, 4.256848030018761);
  return {rho * kRAir * t, rho, t};
}

inline double flight_level_to_m(double fl) { return fl * 100.0 * kFtToM; }

inline double cas_to_tas_ms(double cas_ms, double h_m) {
  Atmosphere a = atmosphere_at(h_m);
  double qdyn = kPSea * (std::pow(1.0 + kRhoSea * cas_ms * cas_ms / (7.0 * kPSea), 3.5) - 1.0);
  return std::sqrt(7.0 * a.p_pa / a.rho * (std::pow(1.0 + qdyn / a.p_pa, 2.0 / 7.0) - 1.0));
}

inline double tas_to_cas_ms(double tas_ms, double h_m) {
  Atmosphere a = atmosphere_at(h_m);
  double qdyn = a.p_pa * (std::pow(1.0 + a.rho * tas_ms * tas_ms / (7.0 * a.p_pa), 3.5) - 1.0);
  return std::sqrt(7.0 * kPSea / kRhoSea * (std::pow(1.0 + qdyn / kPSea, 2.0 / 7.0) - 1.0));
}

inline double cas_to_tas_kt(double cas_kt, double fl) {
  return cas_to_tas_ms(cas_kt * kKtToMs, flight_level_to_m(fl)) / kKtToMs;
}
inline double tas_to_cas_kt(double tas_kt, double fl) {
  return tas_to_cas_ms(tas_kt * kKtToMs, flight_level_to_m(fl)) / kKtToMs;
}
inline double mach_of_tas_kt(double tas_kt, double fl) {
  Atmosphere a = atmosphere_at(flight_level_to_m(fl));
  return tas_kt * kKtToMs / std::sqrt(kGamma * kRAir * a.t_k);
}

}  // namespace airlane::core
