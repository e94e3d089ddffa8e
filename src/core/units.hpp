// Units. The engine (Model, Plant, solvers) works in mm–kg–s: length mm, mass kg, time s,
// force mN (kg·mm/s²), torque mN·mm, angle rad. We use mm rather than m because Simbody's
// integrator error norm is absolute below 1: in metres a pulley travel of tens of µm would be
// under-resolved at accuracy 1e-3 (docs/reference/dependencies.md). Degrees and grams-force
// appear only at the edges (files, CLI, JSON), always in the key name (`_deg`, `_gf`).
#pragma once

namespace strabo::units {

constexpr double kPi = 3.14159265358979323846;
/// Standard gravity, so 1 gf = 9.80665 mN.
constexpr double kMilliNewtonPerGramForce = 9.80665;
constexpr double kRadPerDeg = kPi / 180.0;
constexpr double kDegPerRad = 180.0 / kPi;

constexpr double gfToMilliNewton(double gf) { return gf * kMilliNewtonPerGramForce; }
constexpr double milliNewtonToGf(double mN) { return mN / kMilliNewtonPerGramForce; }
constexpr double degToRad(double deg) { return deg * kRadPerDeg; }
constexpr double radToDeg(double rad) { return rad * kDegPerRad; }
constexpr double gramToKg(double g) { return g * 1e-3; }

/// Prism dioptres for a deviation angle: 100·tan(angle).
double degToPrismDioptre(double deg);

}  // namespace strabo::units
