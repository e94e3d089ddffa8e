// The Plant: the Simbody system built from a Model. The globe is a MobilizedBody::Ball about
// its centre; each free idealized pulley a MobilizedBody::Slider along its axis (a small mass
// with viscous damping, from the model file); a sprung idealized ring and a physiological
// pulley have no body: they are massless and in force balance at every instant. The strands,
// tendons and orbital restraint act through one Force::Custom element that calls
// OrbitMechanics. No Simbody type appears in this header.
//
// Model / data (as Pinocchio's Model and Data): the Plant is the compiled model — the validated
// Model and its OrbitMechanics — immutable after construction and safe to share between
// threads. Everything a run changes lives in a PlantData the caller owns: the Simbody system
// and state (Simbody's System keeps mutable statistics counters, so each data object has its
// own), the bound innervation source and switches, the physiological pulleys' warm start, and
// the force element's workspace. One PlantData per thread; reusing one across runs saves
// building the Simbody system again. The overloads without a PlantData make a fresh one.
//
// Lifecycle: construct a Plant from a Model → make a PlantData from it (builds and realizes
// the Simbody topology) → simulate() / energy() any number of times.
#pragma once
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "model/model.hpp"
#include "plant/mechanics.hpp"

namespace strabo {

/// Innervation of every strand (Model::strandNames() order) as a function of time.
class InnervationSource {
 public:
  virtual ~InnervationSource() = default;
  virtual void innervationAt(double t_s, std::vector<double>& a) const = 0;
  /// Times (s) at which the innervation has kinks or jumps; the integrator stops there.
  virtual std::vector<double> breakpoints() const { return {}; }
};

class ConstantInnervation : public InnervationSource {
 public:
  explicit ConstantInnervation(std::vector<double> a) : a_(std::move(a)) {}
  void innervationAt(double, std::vector<double>& a) const override { a = a_; }

 private:
  std::vector<double> a_;
};

/// Linear interpolation between samples; held constant before the first and after the last.
class PiecewiseLinearInnervation : public InnervationSource {
 public:
  /// @throws Error if times are not strictly increasing or a row has the wrong size or a
  /// value outside [0, 1].
  PiecewiseLinearInnervation(std::vector<double> times_s, std::vector<std::vector<double>> values);
  void innervationAt(double t_s, std::vector<double>& a) const override;
  std::vector<double> breakpoints() const override { return times_; }

 private:
  std::vector<double> times_;
  std::vector<std::vector<double>> values_;
};

struct PlantState {
  double t_s = 0;
  OrbitPose pose;
  OrbitRates rates;
};

/// Simbody's integrators: RK-Merson (4th order, the default), CPodes (BDF), RK3 (3rd order,
/// three force evaluations per step) and semi-explicit Euler 2 (first order in the
/// velocities, second order in the positions by step halving; cheapest per step). The
/// cheaper two are for runs at a loose accuracy checked against a tight reference
/// (bench/peer_mujoco); every command integrates with RK-Merson.
enum class IntegratorKind { RungeKuttaMerson, CPodes, RungeKutta3, SemiExplicitEuler2 };

/// "RK-Merson", "CPodes", "RK3", "semi-explicit Euler 2".
const char* integratorName(IntegratorKind kind);

struct SimulationOptions {
  /// Simbody integrator accuracy (relative, absolute below 1 in mm–kg–s units).
  double accuracy = 1e-6;
  IntegratorKind integrator = IntegratorKind::RungeKuttaMerson;
  double sample_interval_s = 1e-3;  ///< output spacing
  EvaluationOptions forces;         ///< switches for energy tests
  /// Called after each output sample with (t, duration) for progress display.
  std::function<void(double, double)> progress;
};

struct TrajectorySample {
  double t_s = 0;
  Eigen::Quaterniond q_HG = Eigen::Quaterniond::Identity();
  Eigen::Vector3d w_HG_H = Eigen::Vector3d::Zero();
  std::vector<double> pulley_s_mm;
  std::vector<double> pulley_v_mm_s;
  std::vector<Eigen::Vector3d> pulley_d_mm;  ///< physiological pulleys (empty if none)
  /// The restraint's relaxation chain (OrbitPose::restraint_chain_rad; empty if none).
  std::vector<Eigen::Vector3d> restraint_chain_rad;
  std::vector<double> innervation;
};

struct SimulationResult {
  std::vector<TrajectorySample> samples;
  long integrator_steps = 0;
};

class Plant;

/// Per-run state of a Plant (see above). Made for one Plant and used only with it.
class PlantData {
 public:
  explicit PlantData(const Plant& plant);
  ~PlantData();
  PlantData(PlantData&&) noexcept;
  PlantData& operator=(PlantData&&) noexcept;
  PlantData(const PlantData&) = delete;
  PlantData& operator=(const PlantData&) = delete;

 private:
  friend class Plant;
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

class Plant {
 public:
  explicit Plant(const Model& model);
  ~Plant();
  Plant(const Plant&) = delete;
  Plant& operator=(const Plant&) = delete;

  const Model& model() const;
  const OrbitMechanics& mechanics() const;

  /// Integrates the equations of motion from `initial` for `duration_s`.
  /// @throws Error if the integrator fails.
  SimulationResult simulate(const InnervationSource& source, const PlantState& initial,
                            double duration_s, const SimulationOptions& options = {}) const;
  /// The same in the caller's data object (one per thread). @throws Error if `data` was made
  /// for another Plant.
  SimulationResult simulate(const InnervationSource& source, const PlantState& initial,
                            double duration_s, const SimulationOptions& options,
                            PlantData& data) const;

  /// Closed-loop simulation: every `control_interval_s` the controller reads the current
  /// state and sets the innervation, held constant until the next control step (the
  /// integrator is restarted at each change). Samples are taken at every control step.
  using Controller = std::function<void(const PlantState& state, std::vector<double>& a)>;
  SimulationResult simulateControlled(const Controller& controller, const PlantState& initial,
                                      double duration_s, double control_interval_s,
                                      const SimulationOptions& options = {}) const;
  SimulationResult simulateControlled(const Controller& controller, const PlantState& initial,
                                      double duration_s, double control_interval_s,
                                      const SimulationOptions& options, PlantData& data) const;

  /// Kinetic + potential energy (µJ) of a state as Simbody computes it, at innervation `a`
  /// (potential energy is meaningful with force-velocity off and fixed innervation).
  double energy(const PlantState& state, const std::vector<double>& a) const;
  double energy(const PlantState& state, const std::vector<double>& a, PlantData& data) const;

  /// Generalized accelerations check: globe angular acceleration (rad/s², head frame) at a
  /// state, from Simbody's equations of motion.
  Eigen::Vector3d globeAngularAcceleration(const PlantState& state,
                                           const std::vector<double>& a) const;

 private:
  friend class PlantData;
  struct Impl;
  PlantData::Impl& dataFor(PlantData& data) const;
  std::unique_ptr<Impl> impl_;
};

}  // namespace strabo
