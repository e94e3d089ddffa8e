// Force elements of the orbit: one type per tissue behind one small interface.
//
// OrbitMechanics (plant/mechanics.hpp) compiles a Model into a list of elements once, with
// every name (muscle, pulley, strand, elastic) resolved to a typed index; an evaluation then
// computes the muscle paths, asks every element for its forces and potential energy, and lets
// each path transmit the tension its strands and couplings put on it to the globe and the
// pulley rings it passes. Adding a tissue means adding a type here.
//
// Engine units: mm, kg, s, mN, mN·mm (core/units.hpp). Plant-internal header (Eigen only).
#pragma once
#include <Eigen/Core>
#include <cstddef>
#include <string>
#include <vector>

#include "model/model.hpp"
#include "plant/mechanics.hpp"

namespace strabo {

/// An index into one of the Model's lists, typed so a pulley index cannot be passed where a
/// muscle index is meant. Invalid (-1) by default.
template <class Tag>
class TypedIndex {
 public:
  constexpr TypedIndex() = default;
  constexpr explicit TypedIndex(int i) : i_(i) {}
  constexpr bool isValid() const { return i_ >= 0; }
  constexpr int value() const { return i_; }
  constexpr std::size_t k() const { return static_cast<std::size_t>(i_); }
  constexpr bool operator==(TypedIndex o) const { return i_ == o.i_; }
  constexpr bool operator!=(TypedIndex o) const { return i_ != o.i_; }

 private:
  int i_ = -1;
};
using MuscleIndex = TypedIndex<struct MuscleIndexTag>;    ///< Model::muscles
using PulleyIndex = TypedIndex<struct PulleyIndexTag>;    ///< Model::pulleys
using StrandIndex = TypedIndex<struct StrandIndexTag>;    ///< Model::strandNames() order
using ElasticIndex = TypedIndex<struct ElasticIndexTag>;  ///< Model::elastics

/// What an element reads: the state, the innervation, the switches, and the quantities every
/// element shares (globe rotation, pulley positions, the muscle paths at this pose).
struct ElementInput {
  const OrbitPose& pose;
  const OrbitRates& rates;
  const std::vector<double>& a;  ///< strand innervation
  const EvaluationOptions& options;
  const Eigen::Matrix3d& R_HG;                     ///< globe rotation, head frame
  const std::vector<Eigen::Vector3d>& p_pulley_H;  ///< every pulley's position (mm)
  const std::vector<MusclePathState>& paths;       ///< every muscle's path geometry
};

/// Where an element puts its forces. Strands and couplings add tension to their muscle's
/// path (`ev.muscles[m]`: active, passive, coupling, orbital-layer parts); the path transmits
/// it afterwards. Forces on pulleys go to `ev.pulley_force_H_mN`, the orbital restraint's
/// torque to `ev.restraint_torque_H_mNmm`, torques of elastic ends on the globe to
/// `globe_torque_H_mNmm`; elastic strands report their length and tension in `ev`.
struct ElementForces {
  OrbitEvaluation& ev;
  Eigen::Vector3d globe_torque_H_mNmm = Eigen::Vector3d::Zero();
};

enum class ElementKind {
  Strand,
  ElasticLink,
  LayerCoupling,
  GlobeContact,
  PulleyDrag,
  RingSuspension,
  OrbitalRestraint
};
const char* elementKindName(ElementKind kind);

/// One force element. Implementations are immutable after construction (safe to share
/// between threads); everything they need from the Model is copied in and resolved to typed
/// indices when they are built.
class ForceElement {
 public:
  virtual ~ForceElement() = default;
  virtual ElementKind kind() const = 0;
  /// A name for messages and tests, e.g. "LR_GL", "susp_LR", "contact pulley_LR".
  virtual std::string name() const = 0;
  /// Adds this element's forces at the input's state to `out`.
  virtual void calcForce(const ElementInput& in, ElementForces& out) const = 0;
  /// Potential energy stored in the element (mN·mm = µJ); 0 for dissipative elements. With
  /// force-velocity and damping switched off, calcForce is minus its gradient.
  virtual double calcPotentialEnergy(const ElementInput& in) const = 0;
  /// The muscle whose path the element reads and whose tension it adds to (invalid if none).
  virtual MuscleIndex pathMuscle() const { return {}; }
  /// True if the element reads pulley `p`'s position or puts a force on it directly (not
  /// through a muscle path).
  virtual bool actsOnPulley(PulleyIndex) const { return false; }
};

/// A contractile strand (Hill law, plant/muscle_law.hpp): the whole path to the globe, or —
/// the orbital layer of the physiological pulley model — from the origin to its muscle's first
/// pulley, on which it inserts; uniform, or serial segments in force balance.
class Strand final : public ForceElement {
 public:
  Strand(const Model& model, MuscleIndex muscle, int strand_in_muscle, StrandIndex strand,
         PulleyIndex insertion_pulley);
  ElementKind kind() const override { return ElementKind::Strand; }
  std::string name() const override { return name_; }
  void calcForce(const ElementInput& in, ElementForces& out) const override;
  double calcPotentialEnergy(const ElementInput& in) const override;
  MuscleIndex muscle() const { return muscle_; }
  StrandIndex strand() const { return strand_; }
  MuscleIndex pathMuscle() const override { return muscle_; }
  bool actsOnPulley(PulleyIndex p) const override { return insertion_pulley_ == p; }
  /// A layer with its own relaxed length, or inserting on a pulley.
  bool hasOwnLength() const { return own_length_; }
  /// Tension along the path to the globe as slope·a + offset at fixed geometry and rate:
  /// exact for uniform strands; for serial segments the linearisation at a_ref. Strands that
  /// insert on a pulley or have their own relaxed length return false (use evaluate).
  bool calcTensionAffine(const ElementInput& in, double a_ref, double& slope, double& offset) const;
  /// ∂(tension along the path to the globe)/∂a at fixed geometry and rate (closed form; for
  /// serial segments at innervation a_ref): 0 for an orbital layer, which ends on its pulley.
  double calcGlobeTensionSlope(const ElementInput& in, double a_ref) const;
  /// ∂(tension along the path to the globe)/∂(path rate, mm/s) at innervation a (closed form,
  /// through the force–velocity slope): 0 for an orbital layer, or with force–velocity off.
  double calcGlobeTensionRateSlope(const ElementInput& in, double a) const;
  /// True if the strand's tension acts along the path to the globe (not an orbital layer).
  bool actsOnGlobe() const { return !insertion_pulley_.isValid(); }
  bool hasSegments() const { return !segment_area_.empty(); }
  /// Static tension (f_v = 1) and its slope in the strand's length — the orbital layer's path
  /// to its pulley, or the muscle length (path minus tendon) — at the input's innervation, in
  /// closed form (mN, mN/mm). @return false for serial segments (no closed form).
  bool calcStaticTensionSlope(const ElementInput& in, double& tension_mN,
                              double& slope_mN_per_mm) const;
  /// ∂(static tension)/∂a (f_v = 1; mN per unit innervation) at fixed geometry, in closed form,
  /// for the orbital layer (on its pulley) as for a path to the globe. @return false for serial
  /// segments.
  bool calcStaticInnervationSlope(const ElementInput& in, double& slope_mN) const;

 private:
  double forceVelocityFactor(const ElementInput& in, double rate_mm_s, double L0) const;
  /// The strain its static tension is read at: a layer with its own relaxed length, its length
  /// (to its pulley for the orbital layer) over it, − 1; else the muscle's strain.
  double staticStrain(const MusclePathState& path) const;
  MuscleLawSpec law_;
  std::string name_;
  MuscleIndex muscle_;
  StrandIndex strand_;
  PulleyIndex insertion_pulley_;  ///< valid for an orbital layer
  double Fmax_mN_ = 0;
  double gain_ = 1;
  double passive_factor_ = 1;
  double L0_mm_ = 0;  ///< the strand's relaxed length (its own, or the muscle's)
  double muscle_L0_mm_ = 0;
  double vmax_L0_per_s_ = 0;
  bool own_length_ = false;  ///< layered: own L0 or inserting on a pulley
  std::vector<double> segment_area_;
};

/// A passive elastic strand between two ends (orbit, pulley or globe): a pulley suspension or
/// an intermuscular band (ElasticSpec's law, tension only).
class ElasticLink final : public ForceElement {
 public:
  ElasticLink(const Model& model, ElasticIndex index);
  ElementKind kind() const override { return ElementKind::ElasticLink; }
  std::string name() const override { return name_; }
  void calcForce(const ElementInput& in, ElementForces& out) const override;
  double calcPotentialEnergy(const ElementInput& in) const override;
  bool actsOnPulley(PulleyIndex p) const override {
    return (a_.kind == ElasticEnd::Kind::Pulley && a_.pulley == p) ||
           (b_.kind == ElasticEnd::Kind::Pulley && b_.pulley == p);
  }
  /// Adds the derivative of this link's forces on the pulleys with respect to their positions
  /// (closed form) to J: `column[i]` is the first of pulley i's three rows and columns in J, or
  /// -1 for a pulley held fixed. J = −(T′ ∇l ∇lᵀ + T ∇²l), l the link's length. With `dtau`
  /// (3 columns per J column), also the derivative of its torque on the globe (an end on the
  /// globe).
  void addPulleyForceJacobian(const ElementInput& in, const std::vector<int>& column,
                              Eigen::MatrixXd& J, Eigen::MatrixXd* dtau = nullptr) const;

 private:
  struct End {
    ElasticEnd::Kind kind = ElasticEnd::Kind::Orbit;
    PulleyIndex pulley;
    Eigen::Vector3d p_mm = Eigen::Vector3d::Zero();  ///< head frame (orbit) or globe frame
  };
  Eigen::Vector3d position(const End& e, const ElementInput& in) const;
  double stretch(const ElementInput& in, Eigen::Vector3d& pa, Eigen::Vector3d& pb, double& l) const;
  std::string name_;
  ElasticIndex index_;
  End a_, b_;
  double rest_mm_ = 0, scale_mN_ = 0, exponent_ = 0;
};

/// A GL–OL coupling: the shear between a rectus's orbital layer (its insertion on the pulley)
/// and the GL material point `attach_mm` anterior of it in primary position; the point moves
/// with the GL's uniform strain (ElasticSpec::Kind::Coupling).
class LayerCoupling final : public ForceElement {
 public:
  /// @param fraction ξ: the GL material point's place as a fraction of the GL's contractile
  /// length, from the primary-position paths.
  LayerCoupling(const Model& model, ElasticIndex index, MuscleIndex muscle, PulleyIndex pulley,
                double fraction);
  ElementKind kind() const override { return ElementKind::LayerCoupling; }
  std::string name() const override { return name_; }
  void calcForce(const ElementInput& in, ElementForces& out) const override;
  double calcPotentialEnergy(const ElementInput& in) const override;
  MuscleIndex pathMuscle() const override { return muscle_; }
  bool actsOnPulley(PulleyIndex p) const override { return pulley_ == p; }
  PulleyIndex pulley() const { return pulley_; }
  double fraction() const { return fraction_; }
  /// Shear stiffness (mN/mm) and tension (mN) at the input's paths: T = k (l − rest).
  double stiffness_mN_per_mm() const { return scale_mN_ / rest_mm_; }
  double tension_mN(const ElementInput& in) const {
    return stiffness_mN_per_mm() * (length(in) - rest_mm_);
  }

 private:
  double length(const ElementInput& in) const;
  std::string name_;
  ElasticIndex index_;
  MuscleIndex muscle_;
  PulleyIndex pulley_;
  double fraction_ = 0, rest_mm_ = 0, scale_mN_ = 0;
};

/// A physiological pulley rests on the globe rather than enter it: frictionless contact, a
/// stiff radial penalty within a clearance of the surface (no torque on the globe).
class GlobeContact final : public ForceElement {
 public:
  /// CHOSEN: 0.1 mm clearance, 10 N/mm — a 1 N push, far above any muscle force here, moves
  /// the pulley 0.1 mm; the path code needs the point before the globe strictly outside it.
  static constexpr double kClearance_mm = 0.1;
  static constexpr double kStiffness_mN_per_mm = 1e4;
  GlobeContact(const Model& model, PulleyIndex pulley);
  ElementKind kind() const override { return ElementKind::GlobeContact; }
  std::string name() const override { return name_; }
  void calcForce(const ElementInput& in, ElementForces& out) const override;
  double calcPotentialEnergy(const ElementInput& in) const override;
  bool actsOnPulley(PulleyIndex p) const override { return pulley_ == p; }
  /// Adds the contact force's derivative in its pulley's position to J (as
  /// ElasticLink::addPulleyForceJacobian; the one-sided derivative inside the clearance, 0
  /// outside).
  void addPulleyForceJacobian(const ElementInput& in, const std::vector<int>& column,
                              Eigen::MatrixXd& J) const;

 private:
  std::string name_;
  PulleyIndex pulley_;
  double radius_mm_ = 0;
};

/// Viscous drag on a pulley (along its rod for a ring, isotropic for a physiological pulley).
/// Dissipative: no potential energy.
class PulleyDrag final : public ForceElement {
 public:
  PulleyDrag(const Model& model, PulleyIndex pulley);
  ElementKind kind() const override { return ElementKind::PulleyDrag; }
  std::string name() const override { return name_; }
  void calcForce(const ElementInput& in, ElementForces& out) const override;
  double calcPotentialEnergy(const ElementInput&) const override { return 0.0; }
  bool actsOnPulley(PulleyIndex p) const override { return pulley_ == p; }

 private:
  std::string name_;
  PulleyIndex pulley_;
  bool physiological_ = false;
  Eigen::Vector3d axis_ = Eigen::Vector3d::UnitY();
  double damping_mNs_per_mm_ = 0;
};

/// The suspension of an idealized ring along its rod: a linear spring about the ring's
/// primary-position equilibrium, F = −k (s − s_rest) along the axis, U = ½ k (s − s_rest)².
class RingSuspension final : public ForceElement {
 public:
  /// @param rest_mm the ring's equilibrium along its rod in primary position (its free
  /// equilibrium: the spring is unloaded there, so primary position is unchanged).
  RingSuspension(const Model& model, PulleyIndex pulley, double rest_mm);
  ElementKind kind() const override { return ElementKind::RingSuspension; }
  std::string name() const override { return name_; }
  void calcForce(const ElementInput& in, ElementForces& out) const override;
  double calcPotentialEnergy(const ElementInput& in) const override;
  PulleyIndex pulley() const { return pulley_; }
  double stiffness_mN_per_mm() const { return k_mN_per_mm_; }
  double rest_mm() const { return rest_mm_; }

 private:
  double stretch(const ElementInput& in) const;
  std::string name_;
  PulleyIndex pulley_;
  Eigen::Vector3d axis_ = Eigen::Vector3d::UnitY();
  double k_mN_per_mm_ = 0, rest_mm_ = 0;
};

/// The passive orbital restraint of the globe: torque = -k·θ - b·ω (θ the rotation vector),
/// or, with relaxation elements, the Kelvin chain's (mechanics.hpp RestraintChain), which also
/// puts the chain's rates in `ev.restraint_chain_rate_rad_s`.
class OrbitalRestraint final : public ForceElement {
 public:
  explicit OrbitalRestraint(const Model& model);
  ElementKind kind() const override { return ElementKind::OrbitalRestraint; }
  std::string name() const override { return "orbital restraint"; }
  void calcForce(const ElementInput& in, ElementForces& out) const override;
  double calcPotentialEnergy(const ElementInput& in) const override;

 private:
  RestraintChain chain_;  ///< the single Voigt element when it has no relaxation elements
};

}  // namespace strabo
