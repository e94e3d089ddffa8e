// Saccades: inverse-controlled (per-step QP) or driven by the abducens firing-rate model, and
// their main-sequence metrics. A library function so the CLI and the tests share it.
#pragma once
#include <string>
#include <vector>

#include "control/dynamic.hpp"
#include "control/fixation.hpp"
#include "control/trajectory.hpp"
#include "plant/plant.hpp"

namespace strabo {

enum class SaccadeDrive {
  Solver,   ///< per-step inverse control (Eq 5.1)
  Abducens  ///< FR = b + kE + rĖ (Sylvestre & Cullen 1999; b 156, k 4.2, r 5.0 from Wei §5.4.1)
};

struct SaccadeOptions {
  double onset_s = 0.02;   ///< fixation before the saccade
  double settle_s = 0.25;  ///< simulated after the desired movement ends
  SaccadeDrive drive = SaccadeDrive::Solver;
  DynamicOptions control;
  // Abducens model (spikes/s, deg, deg/s): only the ratio r/k shapes the normalised drive.
  double abducens_k = 4.2;
  double abducens_r = 5.0;
  /// If set (with drive Solver), the innervation is the one this *normal* plant's inverse
  /// control uses for the same saccade, replayed on the simulated (e.g. paretic) plant: the
  /// paretic eye when the healthy fellow eye fixates (Hering's law; Wei Figs 5.16–5.17).
  const Plant* normal_reference = nullptr;
};

struct SaccadeMetrics {
  double amplitude_deg = 0;
  double peak_velocity_dps = 0;
  double duration_s = 0;  ///< speed above 20 °/s (the onset/offset criterion of Eq 5.2)
  double end_error_deg = 0;          ///< achieved vs target orientation at the end
  double end_listing_torsion_deg = 0;
  double max_tracking_error_deg = 0;  ///< during the movement (onset to end of desired)
  double settled_tracking_error_deg = 0;  ///< max over the last 100 ms
};

struct SaccadeRun {
  std::vector<TrajectorySample> samples;
  std::vector<Eigen::Quaterniond> desired;  ///< at each sample time
  FixationResult start, end;
  SaccadeMetrics metrics;
  ControllerStats controller;
  double desired_duration_s = 0;
};

/// Runs a saccade between two gazes (eye-relative Fick H,V in degrees; Listing's law at both
/// ends). @throws Error if either gaze is unreachable or the integration fails.
SaccadeRun runSaccade(const Plant& plant, double from_h, double from_v, double to_h, double to_v,
                      const SaccadeOptions& options = {});

/// Metrics of any run against a desired trajectory.
SaccadeMetrics measureSaccade(const Model& model, const std::vector<TrajectorySample>& samples,
                              const std::vector<Eigen::Quaterniond>& desired,
                              const Eigen::Quaterniond& target, double move_begin_s,
                              double move_end_s);

/// Speed (deg/s) of each sample, from the sampled angular velocity.
std::vector<double> sampleSpeedsDps(const std::vector<TrajectorySample>& samples);

}  // namespace strabo
