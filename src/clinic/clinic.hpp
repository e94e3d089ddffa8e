// Clinic: pathologies and surgeries as Model → Model functions, and binocular alignment
// (Hering's law, Hess/Lancaster charts). The plant never learns what a recession is: it builds
// whatever Model it is given.
#pragma once
#include <string>
#include <vector>

#include "control/fixation.hpp"
#include "model/model.hpp"

namespace strabo::clinic {

// ---------------------------------------------------------------- pathology
/// Muscles of a cranial nerve: CN3 (oculomotor) MR SR IR IO, CN4 (trochlear) SO,
/// CN6 (abducens) LR. A muscle name gives itself. @throws Error for other names.
std::vector<std::string> musclesOf(const std::string& muscle_or_nerve);

/// "SO=0,CN6=0.3": palsy with the residual fraction of innervation reaching the muscles.
Model applyPalsy(const Model& model, const std::string& spec);
/// "IR=3": passive stiffness factor (restriction, fibrosis).
Model applyStiffness(const Model& model, const std::string& spec);
/// "LR=0.5": strength factor (weakness of the muscle itself).
Model applyWeakness(const Model& model, const std::string& spec);

// ---------------------------------------------------------------- surgery
/// One operation on one muscle, in millimetres along the muscle or the globe.
///  recess:MM     insertion moved MM back along the globe, along the muscle's path
///  advance:MM    insertion moved MM forward (a negative recession)
///  resect:MM     MM of muscle removed (relaxed length shortened), insertion kept
///  tuck:MM / plicate:MM  tendon folded by MM (tendon shortened; beyond the tendon, the muscle)
///  transpose-<M>:MM  insertion moved MM along the globe towards muscle M's insertion
///  faden:MM      posterior fixation suture MM behind the insertion: the muscle acts from
///                the suture point (insertion moved back MM, tendon shortened MM)
Model applySurgery(const Model& model, const std::string& muscle, const std::string& operation,
                   double mm);

struct SurgeryStep {
  std::string eye;  ///< right, left, affected, fellow, or "" (the --eye eye)
  std::string muscle, operation;
  double mm = 0;
};
/// "[EYE:]MUSCLE:OPERATION:MM,..." @throws Error naming the bad item.
std::vector<SurgeryStep> parseSurgery(const std::string& spec);

// ---------------------------------------------------------------- binocular
enum class HeringMode {
  /// Both eyes receive the version command: the non-fixing eye gets the innervation its normal
  /// counterpart needs for the head-frame orientation that the fixing eye's innervation would
  /// give a normal fixing eye (default; two normal mirror-image eyes are exactly aligned).
  Command,
  /// Yoked muscles receive numerically equal innervation (right LR ↔ left MR, ...).
  Literal
};

struct BinocularSetup {
  Model right, left;            ///< actual eyes (with pathology / surgery)
  Model right_normal, left_normal;  ///< their normal counterparts (Hering's reference)
  EyeSide affected = EyeSide::Right;
  HeringMode hering = HeringMode::Command;
};

struct Deviation {
  double right_deg = 0, up_deg = 0;  ///< head-fixed gaze of the target
  EyeSide fixing = EyeSide::Left;
  double horizontal_deg = 0;  ///< + = eso
  double vertical_deg = 0;    ///< + = the affected eye higher
  double torsion_deg = 0;     ///< + = excyclo (of the non-fixing eye)
  Eigen::Quaterniond non_fixing_q = Eigen::Quaterniond::Identity();
  Eigen::Quaterniond fixing_q = Eigen::Quaterniond::Identity();
};

/// Eye-relative Fick H for a head-fixed horizontal gaze (right eye: +right = abduction).
double eyeRelativeHorizontal(double right_deg, EyeSide eye);

/// The deviation of the non-fixing eye when `fixing` fixates the head-fixed target.
/// @throws Error if the fixing eye cannot reach the target.
Deviation deviationAt(const BinocularSetup& setup, EyeSide fixing, double right_deg, double up_deg);

/// The yoke of a muscle in the other eye (Hering): LR↔MR, SR↔IO, IR↔SO.
std::string yokeOf(const std::string& muscle);

}  // namespace strabo::clinic
