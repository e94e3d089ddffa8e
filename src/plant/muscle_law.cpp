#include "plant/muscle_law.hpp"

#include <cmath>

namespace strabo::muscle_law {

double activeForceLength(const MuscleLawSpec& L, double e) {
  const double x = (e - L.active_peak_strain) / L.active_width;
  return std::exp(-x * x);
}

double activeForceLengthIntegral(const MuscleLawSpec& L, double e) {
  const double x = (e - L.active_peak_strain) / L.active_width;
  return L.active_width * 0.5 * std::sqrt(M_PI) * (1.0 + std::erf(x));
}

double passiveForceLength(const MuscleLawSpec& L, double e) {
  const double x = e - L.passive_slack_strain;
  if (x <= 0) return 0.0;
  const double t = L.passive_toe_strain;
  double f = x + t * std::expm1(-x / t);  // x - t(1 - e^{-x/t})
  const double y = x - L.leash_strain;
  if (y > 0) {
    const double k = L.leash_exponent;
    f += (std::expm1(k * y) - k * y) / k;
  }
  return L.passive_slope * f;
}

double passiveForceLengthIntegral(const MuscleLawSpec& L, double e) {
  const double x = e - L.passive_slack_strain;
  if (x <= 0) return 0.0;
  const double t = L.passive_toe_strain;
  // integral 0..x of (u - t + t e^{-u/t}) du = x^2/2 - t x + t^2 (1 - e^{-x/t})
  double F = 0.5 * x * x - t * x - t * t * std::expm1(-x / t);
  const double y = x - L.leash_strain;
  if (y > 0) {
    const double k = L.leash_exponent;
    // integral 0..y of (e^{kv} - 1 - kv)/k dv = ((e^{ky} - 1)/k - y - k y^2/2)/k
    F += (std::expm1(k * y) / k - y - 0.5 * k * y * y) / k;
  }
  return L.passive_slope * F;
}

double forceVelocity(const MuscleLawSpec& L, double v) {
  const double a = L.hill_a;
  if (v <= -1.0) return 0.0;
  if (v <= 0.0) return (1.0 + v) / (1.0 - v / a);  // Hill 1938 hyperbola, a = a/F0
  // Eccentric branch: rises from 1 to eccentric_max with the concentric slope at 0.
  const double E = L.eccentric_max;
  if (E <= 1.0) return 1.0;
  const double c = (1.0 + 1.0 / a) / (E - 1.0);
  return E - (E - 1.0) * std::exp(-c * v);
}

}  // namespace strabo::muscle_law
