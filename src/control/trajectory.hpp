// Desired eye trajectories for the dynamic inverse problem: saccades shaped by the human main
// sequence, and smooth pursuit. Orientations are head-frame quaternions (core/rotation.hpp).
#pragma once
#include <Eigen/Geometry>

#include "core/rotation.hpp"

namespace strabo {

struct DesiredState {
  Eigen::Quaterniond q = Eigen::Quaterniond::Identity();
  Eigen::Vector3d w = Eigen::Vector3d::Zero();      ///< rad/s, head frame
  Eigen::Vector3d alpha = Eigen::Vector3d::Zero();  ///< rad/s², head frame
};

class Trajectory {
 public:
  virtual ~Trajectory() = default;
  virtual Eigen::Quaterniond orientation(double t_s) const = 0;
  /// Orientation, angular velocity and acceleration (central differences of orientation()).
  DesiredState at(double t_s) const;
};

/// The human saccadic main sequence used by strabo.
///  peak velocity V(A) = 462·(1 - exp(-A/9.1°)) °/s — the exponential fit to the horizontal
///    video norms of 100 subjects (PMC6143243: 5° 213 ± 29, 15° 352 ± 50, 30° 455 ± 67 °/s;
///    fit in docs/reference/anatomy.md §10.1), consistent with Collewijn et al. 1988's 502 ± 32 °/s
///    saturation for ≥ 40°;
///  profile: velocity ∝ sin(πt/D), whose peak/mean velocity π/2 ≈ 1.57 matches Collewijn et
///    al. 1988's ≈ 1.6; so D = (π/2)·A/V(A). Durations then exceed Carpenter 1988's
///    D ≈ 2.2·A + 21 ms by 15–25 % (real saccades are skewed; a symmetric profile cannot
///    match both the peak velocity and the thresholded duration).
struct MainSequence {
  static double peakVelocityDps(double amplitude_deg);
  static double durationS(double amplitude_deg);
};

/// A saccade from one orientation to another: rotation about the fixed (head-frame) axis of
/// q1·q0⁻¹ with the main-sequence time course (s = (1 − cos πx)/2, x = (t − onset)/D).
class SaccadeTrajectory : public Trajectory {
 public:
  SaccadeTrajectory(const Eigen::Quaterniond& q0, const Eigen::Quaterniond& q1, double onset_s,
                    double duration_s);
  Eigen::Quaterniond orientation(double t_s) const override;
  double amplitudeDeg() const;
  double onset() const { return onset_; }
  double duration() const { return duration_; }
  /// Normalised progress s(t) in [0, 1] and its derivative (1/s).
  double progress(double t_s) const;
  double progressRate(double t_s) const;

 private:
  Eigen::Quaterniond q0_;
  Eigen::Vector3d rotvec_;
  double onset_, duration_;
};

/// Sinusoidal pursuit about primary position with Listing's law: eye-relative
/// H(t) (or V(t)) = amplitude·sin(2πt/period).
class PursuitTrajectory : public Trajectory {
 public:
  PursuitTrajectory(double amplitude_deg, double period_s, bool horizontal, EyeSide eye);
  Eigen::Quaterniond orientation(double t_s) const override;

 private:
  double amplitude_, period_;
  bool horizontal_;
  EyeSide eye_;
};

}  // namespace strabo
