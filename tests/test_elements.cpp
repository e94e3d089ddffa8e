// Force elements (plant/elements.hpp): one property suite run for every element type, the
// muscle law against closed forms, the dynamic torque map against finite differences, and
// the allocation-free evaluation.
#include <atomic>
#include <cmath>
#include <cstdlib>
#include <new>

#include "core/rotation.hpp"
#include "model/urdf.hpp"
#include "plant/elements.hpp"
#include "plant/mechanics.hpp"
#include "plant/muscle_law.hpp"
#include "sprung_rings.hpp"
#include "strabo_test.hpp"

using namespace strabo;
using strabo::test::near;

// ---- allocation counter (for the allocation-free evaluation test) ----------------------
namespace {
std::atomic<long> g_allocations{0};
std::atomic<bool> g_counting{false};
}  // namespace
#pragma GCC diagnostic ignored "-Wmismatched-new-delete"  // malloc/free pairs, as replaced below
void* operator new(std::size_t n) {
  if (g_counting.load(std::memory_order_relaxed))
    g_allocations.fetch_add(1, std::memory_order_relaxed);
  if (void* p = std::malloc(n ? n : 1)) return p;
  throw std::bad_alloc();
}
void operator delete(void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }

namespace {

/// "FILE+sprung": FILE with its rings given an axial suspension (support/sprung_rings.hpp).
Model loadModel(const std::string& file) {
  const auto plus = file.find("+sprung");
  if (plus != std::string::npos) return test::sprungRingModel(file.substr(0, plus));
  return readModel(test::sourcePath("models/" + file));
}

/// One element type on one model: the case the generic suite runs.
struct ElementCase {
  const char* label;
  const char* model_file;
  ElementKind kind;
};
std::ostream& operator<<(std::ostream& os, const ElementCase& c) { return os << c.label; }

const ElementCase kConservativeCases[] = {
    {"UniformStrand", "normal_idealized.urdf", ElementKind::Strand},
    {"SegmentedStrand", "normal_idealized_segmented.urdf", ElementKind::Strand},
    {"LayeredStrand", "normal_physiological.urdf", ElementKind::Strand},
    {"ElasticLink", "normal_physiological.urdf", ElementKind::ElasticLink},
    {"LayerCoupling", "normal_physiological.urdf", ElementKind::LayerCoupling},
    {"GlobeContact", "normal_physiological.urdf", ElementKind::GlobeContact},
    {"OrbitalRestraint", "normal_idealized.urdf", ElementKind::OrbitalRestraint},
    {"RingSuspension", "normal_idealized.urdf+sprung", ElementKind::RingSuspension},
};

std::vector<std::size_t> elementsOfKind(const OrbitMechanics& mech, ElementKind kind) {
  std::vector<std::size_t> out;
  for (std::size_t e = 0; e < mech.elements().size(); ++e)
    if (mech.elements()[e]->kind() == kind) out.push_back(e);
  return out;
}

/// A generic configuration off every symmetry: the globe rotated, idealized rings displaced
/// along their rods, physiological pulleys displaced in 3-D — and, for the globe contact, the
/// first physiological pulley pushed to within its clearance of the globe.
OrbitPose testPose(const OrbitMechanics& mech, ElementKind kind, EyeSide eye = EyeSide::Right) {
  const Model& m = mech.model();
  OrbitPose p;
  p.q_HG = fickToQuaternion({12, -8, 3}, eye);
  p.pulley_s_mm.assign(m.pulleys.size(), 0.0);
  p.pulley_d_mm.assign(m.pulleys.size(), Eigen::Vector3d::Zero());
  const double sx = eye == EyeSide::Right ? 1.0 : -1.0;  // mirror the test state too
  bool first = true;
  for (std::size_t i = 0; i < m.pulleys.size(); ++i) {
    const double k = static_cast<double>(i);
    if (m.pulleys[i].kind == PulleyKind::Idealized) p.pulley_s_mm[i] = 0.3 - 0.2 * k;
    if (m.pulleys[i].kind != PulleyKind::Physiological) continue;
    p.pulley_d_mm[i] = Eigen::Vector3d(sx * (0.2 - 0.1 * k), 0.15 * k - 0.3, 0.1 + 0.05 * k);
    if (kind == ElementKind::GlobeContact && first) {
      // |x| = R + clearance/2: inside the contact's range.
      const Eigen::Vector3d x0 = m.pulleys[i].position_mm;
      const double target = m.globe.radius_mm + 0.5 * GlobeContact::kClearance_mm;
      p.pulley_d_mm[i] = x0.normalized() * target - x0;
      first = false;
    }
  }
  return p;
}

const EvaluationOptions kConservative{false, false, false, true};

/// Generalized coordinates: a head-frame rotation of the globe (3), each ring's slide along
/// its rod (1), each physiological pulley's displacement (3); generalized forces to match.
struct Generalized {
  Eigen::VectorXd force;
  double energy = 0;
};
Generalized generalized(const OrbitMechanics& mech, const OrbitPose& pose,
                        const std::vector<double>& a, const std::vector<std::size_t>& only,
                        const EvaluationOptions& opt = kConservative,
                        const OrbitRates& rates = OrbitRates{}) {
  const Model& m = mech.model();
  OrbitEvaluation ev;
  mech.evaluateElements(pose, rates, a, opt, only, ev);
  std::vector<double> f(ev.globe_torque_H_mNmm.data(), ev.globe_torque_H_mNmm.data() + 3);
  for (std::size_t i = 0; i < m.pulleys.size(); ++i) {
    if (m.pulleys[i].kind == PulleyKind::Idealized) f.push_back(ev.pulley_axial_force_mN[i]);
    if (m.pulleys[i].kind == PulleyKind::Physiological)
      for (int c = 0; c < 3; ++c) f.push_back(ev.pulley_force_H_mN[i][c]);
  }
  return {Eigen::Map<Eigen::VectorXd>(f.data(), static_cast<Eigen::Index>(f.size())),
          ev.potential_energy_uJ};
}
/// The pose moved by dx in the generalized coordinates.
OrbitPose displaced(const OrbitMechanics& mech, const OrbitPose& pose, const Eigen::VectorXd& dx) {
  const Model& m = mech.model();
  OrbitPose p = pose;
  p.q_HG = (rotationVectorToQuaternion(dx.head<3>()) * pose.q_HG).normalized();
  Eigen::Index j = 3;
  for (std::size_t i = 0; i < m.pulleys.size(); ++i) {
    if (m.pulleys[i].kind == PulleyKind::Idealized) p.pulley_s_mm[i] += dx[j++];
    if (m.pulleys[i].kind == PulleyKind::Physiological) {
      p.pulley_d_mm[i] += dx.segment<3>(j);
      j += 3;
    }
  }
  return p;
}
/// Innervation off the tonic set (strands differ, none at 0 or 1).
std::vector<double> testInnervation(const Model& m) {
  auto a = m.tonicInnervation();
  for (std::size_t i = 0; i < a.size(); ++i)
    a[i] = std::min(0.9, a[i] + 0.03 * static_cast<double>(i % 4));
  return a;
}

class ElementProperties : public ::testing::TestWithParam<ElementCase> {};

TEST_P(ElementProperties, ForceIsMinusTheEnergyGradient) {
  // Oracle: central finite differences of the element's own potential energy in every
  // generalized coordinate, step h = 1e-6 (rad, mm); tolerance √h relative to the largest
  // generalized force (truncation h² and round-off ε|U|/h are both far below it).
  const auto& c = GetParam();
  const OrbitMechanics mech(loadModel(c.model_file));
  const auto only = elementsOfKind(mech, c.kind);
  ASSERT_FALSE(only.empty()) << c.label;
  const OrbitPose pose = testPose(mech, c.kind);
  const auto a = testInnervation(mech.model());
  const Generalized g0 = generalized(mech, pose, a, only);
  const double h = 1e-6, tol = std::sqrt(h) * std::max(g0.force.cwiseAbs().maxCoeff(), 1e-3);
  EXPECT_GT(g0.force.norm(), 1e-3)
      << c.label << ": the element exerts no force here (test vacuous)";
  for (Eigen::Index j = 0; j < g0.force.size(); ++j) {
    Eigen::VectorXd dx = Eigen::VectorXd::Zero(g0.force.size());
    dx[j] = h;
    const double up = generalized(mech, displaced(mech, pose, dx), a, only).energy;
    const double dn = generalized(mech, displaced(mech, pose, -dx), a, only).energy;
    EXPECT_TRUE(near(g0.force[j], -(up - dn) / (2 * h), tol)) << c.label << " coordinate " << j;
  }
}

TEST_P(ElementProperties, EnergyIsConservedInAClosedSystem) {
  // Oracle: energy balance. The globe (the model's inertia), the rings (the model's masses)
  // and the physiological pulleys (CHOSEN test mass 1 g: heavy enough that 4 ms of motion
  // stays within a fraction of a millimetre; conservation does not depend on the masses) move
  // under this element type alone — plus the globe contact where there are physiological
  // pulleys, so that none is pulled into the globe — with conservative switches, from a
  // moving start; classical RK4 with h = 1e-5 s over 4 ms. The total energy's drift must stay
  // below 1e-4 of the energy exchanged between kinetic and potential (RK4's energy error is
  // O((ω h)^4); ω h ≤ 0.03 for the stiffest element, the contact: sqrt(1e4 mN/mm / 1 g)·h).
  const auto& c = GetParam();
  const OrbitMechanics mech(loadModel(c.model_file));
  const Model& m = mech.model();
  auto only = elementsOfKind(mech, c.kind);
  if (c.kind != ElementKind::GlobeContact)
    for (std::size_t e : elementsOfKind(mech, ElementKind::GlobeContact)) only.push_back(e);
  const auto a = testInnervation(m);
  const OrbitPose pose0 = testPose(mech, c.kind);
  const Eigen::Index n = generalized(mech, pose0, a, only).force.size();
  Eigen::VectorXd mass(n);
  mass.head<3>().setConstant(m.globe.inertia_kgmm2);
  {
    Eigen::Index j = 3;
    for (const auto& p : m.pulleys) {
      if (p.kind == PulleyKind::Idealized) mass[j++] = p.mass_kg;
      if (p.kind == PulleyKind::Physiological) {
        mass.segment<3>(j).setConstant(1e-3);
        j += 3;
      }
    }
  }
  // State y = [q (4), ω (3), pulley displacements from pose0 (n-3), their rates (n-3)]. The
  // globe is an isotropic sphere: I·dω/dt = τ exactly (no gyroscopic term), dq/dt = ½ ω∘q.
  const Eigen::Index np = n - 3;
  auto poseOf = [&](const Eigen::VectorXd& y) {
    Eigen::VectorXd dx = Eigen::VectorXd::Zero(n);
    dx.tail(np) = y.segment(7, np);
    OrbitPose p = displaced(mech, pose0, dx);
    p.q_HG = Eigen::Quaterniond(y[0], y[1], y[2], y[3]).normalized();
    return p;
  };
  auto deriv = [&](const Eigen::VectorXd& y) {
    const Eigen::VectorXd f = generalized(mech, poseOf(y), a, only).force;
    Eigen::VectorXd d(y.size());
    const Eigen::Quaterniond q(y[0], y[1], y[2], y[3]);
    const Eigen::Quaterniond w(0, y[4], y[5], y[6]);
    const Eigen::Quaterniond qd = w * q;
    d.head<4>() = 0.5 * Eigen::Vector4d(qd.w(), qd.x(), qd.y(), qd.z());
    d.segment<3>(4) = f.head<3>() / m.globe.inertia_kgmm2;
    d.segment(7, np) = y.segment(7 + np, np);
    d.segment(7 + np, np) = f.tail(np).cwiseQuotient(mass.tail(np));
    return d;
  };
  auto kinetic = [&](const Eigen::VectorXd& y) {
    return 0.5 * m.globe.inertia_kgmm2 * y.segment<3>(4).squaredNorm() +
           0.5 * y.segment(7 + np, np).dot(mass.tail(np).cwiseProduct(y.segment(7 + np, np)));
  };
  auto energy = [&](const Eigen::VectorXd& y) {
    return kinetic(y) + generalized(mech, poseOf(y), a, only).energy;
  };
  Eigen::VectorXd y = Eigen::VectorXd::Zero(7 + 2 * np);
  y[0] = pose0.q_HG.w();
  y[1] = pose0.q_HG.x();
  y[2] = pose0.q_HG.y();
  y[3] = pose0.q_HG.z();
  y.segment<3>(4) = Eigen::Vector3d(2.0, -3.0, 1.0);                             // rad/s
  for (Eigen::Index j = 0; j < np; ++j) y[7 + np + j] = 5.0 * (j % 2 ? 1 : -1);  // mm/s
  const double e0 = energy(y), ke0 = kinetic(y);
  const double dt = 1e-5;
  double drift = 0, exchanged = 0;
  for (int k = 1; k <= 400; ++k) {
    const Eigen::VectorXd k1 = deriv(y);
    const Eigen::VectorXd k2 = deriv(y + 0.5 * dt * k1);
    const Eigen::VectorXd k3 = deriv(y + 0.5 * dt * k2);
    const Eigen::VectorXd k4 = deriv(y + dt * k3);
    y += dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4);
    y.head<4>().normalize();
    if (k % 10 == 0) {
      drift = std::max(drift, std::abs(energy(y) - e0));
      exchanged = std::max(exchanged, std::abs(kinetic(y) - ke0));
    }
  }
  EXPECT_GT(exchanged, 1e-6 * ke0) << c.label << ": no energy exchanged (test vacuous)";
  EXPECT_LT(drift, 1e-4 * exchanged)
      << c.label << ": drift " << drift << " µJ, exchanged " << exchanged << " µJ";
}

TEST_P(ElementProperties, LeftEyeIsTheMirrorImage) {
  // Equivalent-model oracle: the element in the mirrored model at the mirrored state gives
  // the mirrored torque (an axial vector: (x, -y, -z)), mirrored pulley forces ((-x, y, z)),
  // the same axial ring forces and the same energy. Tolerance 1e-9 relative (round-off).
  const auto& c = GetParam();
  const Model right = loadModel(c.model_file);
  const OrbitMechanics mr(right), ml(mirrorModel(right));
  const auto only = elementsOfKind(mr, c.kind);
  ASSERT_EQ(only, elementsOfKind(ml, c.kind));
  const OrbitPose pr = testPose(mr, c.kind, EyeSide::Right),
                  pl = testPose(ml, c.kind, EyeSide::Left);
  EXPECT_LT(angleBetweenDeg(pl.q_HG, mirrorQuaternion(pr.q_HG)), 1e-9);
  const auto a = testInnervation(right);
  const Generalized gr = generalized(mr, pr, a, only), gl = generalized(ml, pl, a, only);
  ASSERT_EQ(gr.force.size(), gl.force.size());
  Eigen::VectorXd mirrored = gr.force;
  mirrored[1] = -mirrored[1];
  mirrored[2] = -mirrored[2];
  Eigen::Index j = 3;
  for (const auto& p : right.pulleys) {
    if (p.kind == PulleyKind::Idealized) ++j;
    if (p.kind == PulleyKind::Physiological) {
      mirrored[j] = -mirrored[j];
      j += 3;
    }
  }
  const double scale = gr.force.cwiseAbs().maxCoeff();
  EXPECT_GT(scale, 1e-3) << c.label;
  for (Eigen::Index k = 0; k < gr.force.size(); ++k)
    EXPECT_TRUE(near(gl.force[k], mirrored[k], 1e-9 * scale + 1e-12))
        << c.label << " coordinate " << k;
  EXPECT_TRUE(near(gl.energy, gr.energy, 1e-9 * std::abs(gr.energy) + 1e-12)) << c.label;
}

INSTANTIATE_TEST_SUITE_P(EveryConservativeType, ElementProperties,
                         ::testing::ValuesIn(kConservativeCases),
                         [](const auto& info) { return std::string(info.param.label); });

}  // namespace

TEST(Elements, EveryTissueIsAnElementOfItsType) {
  // The physiological model compiles to: one strand per strand, one element per elastic
  // (links or couplings by kind), a contact per physiological pulley, a drag per pulley, one
  // restraint; names carry the tissue.
  const Model m = loadModel("normal_physiological.urdf");
  const OrbitMechanics mech(m);
  std::size_t strands = 0, links = 0, couplings = 0, contacts = 0, drags = 0, rings = 0,
              restraints = 0;
  for (const auto& e : mech.elements()) switch (e->kind()) {
      case ElementKind::Strand:
        ++strands;
        break;
      case ElementKind::ElasticLink:
        ++links;
        break;
      case ElementKind::LayerCoupling:
        ++couplings;
        break;
      case ElementKind::GlobeContact:
        ++contacts;
        break;
      case ElementKind::PulleyDrag:
        ++drags;
        break;
      case ElementKind::RingSuspension:
        ++rings;
        break;
      case ElementKind::OrbitalRestraint:
        ++restraints;
        break;
    }
  std::size_t nc = 0, nphys = 0;
  for (const auto& el : m.elastics) nc += el.kind == ElasticSpec::Kind::Coupling;
  for (const auto& p : m.pulleys) nphys += p.kind == PulleyKind::Physiological;
  EXPECT_EQ(strands, m.strandNames().size());
  EXPECT_EQ(couplings, nc);
  EXPECT_EQ(links, m.elastics.size() - nc);
  EXPECT_EQ(contacts, nphys);
  EXPECT_EQ(drags, m.pulleys.size());
  EXPECT_EQ(restraints, 1u);
  EXPECT_EQ(rings, 0u);  // physiological pulleys are held by their suspensions, not sprung rings
  EXPECT_EQ(mech.elements().front()->name(), m.strandNames().front());
}

TEST(Elements, PulleyDragDissipatesAtItsDampingRate) {
  // Closed form: a viscous drag c on a pulley moving at v removes power c·|v|² (the force is
  // -c·v along the rod for a ring, -c·v for a physiological pulley) and stores no energy.
  for (const char* file : {"normal_idealized.urdf", "normal_physiological.urdf"}) {
    const OrbitMechanics mech(loadModel(file));
    const Model& m = mech.model();
    const auto only = elementsOfKind(mech, ElementKind::PulleyDrag);
    OrbitRates rates;
    rates.pulley_v_mm_s.assign(m.pulleys.size(), 0.0);
    rates.pulley_vel_mm_s.assign(m.pulleys.size(), Eigen::Vector3d::Zero());
    double expected = 0;
    for (std::size_t i = 0; i < m.pulleys.size(); ++i) {
      const double c = m.pulleys[i].damping_mNs_per_mm;
      if (m.pulleys[i].kind == PulleyKind::Physiological) {
        rates.pulley_vel_mm_s[i] = Eigen::Vector3d(1.0 + i, -2.0, 0.5);
        expected += c * rates.pulley_vel_mm_s[i].squaredNorm();
      } else if (m.pulleys[i].kind == PulleyKind::Idealized) {
        rates.pulley_v_mm_s[i] = 3.0 - static_cast<double>(i);
        expected += c * rates.pulley_v_mm_s[i] * rates.pulley_v_mm_s[i];
      }
    }
    ASSERT_GT(expected, 0) << file;
    OrbitEvaluation ev;
    mech.evaluateElements(testPose(mech, ElementKind::PulleyDrag), rates, testInnervation(m),
                          EvaluationOptions{}, only, ev);
    double power = 0;
    for (std::size_t i = 0; i < m.pulleys.size(); ++i)
      power += m.pulleys[i].kind == PulleyKind::Physiological
                   ? ev.pulley_force_H_mN[i].dot(rates.pulley_vel_mm_s[i])
                   : ev.pulley_force_H_mN[i].dot(rates.pulley_v_mm_s[i] * m.pulleys[i].axis);
    EXPECT_TRUE(near(power, -expected, 1e-12, 1e-12)) << file;
    EXPECT_EQ(ev.potential_energy_uJ, 0.0);
    EXPECT_TRUE(near(ev.globe_torque_H_mNmm.norm(), 0, 1e-15));
  }
}

// ---- the muscle law against closed forms -----------------------------------------------

namespace {
const MuscleLawSpec& law() {
  static const MuscleLawSpec L = loadModel("normal_idealized.urdf").law;
  return L;
}
/// Composite Simpson quadrature of f on [a, b] with n (even) intervals: an independent oracle
/// for the closed-form energy integrals.
template <class F>
double simpson(F f, double a, double b, int n) {
  const double h = (b - a) / n;
  double s = f(a) + f(b);
  for (int i = 1; i < n; ++i) s += (i % 2 ? 4.0 : 2.0) * f(a + i * h);
  return s * h / 3.0;
}
}  // namespace

TEST(MuscleLaw, ForceVelocityIsHillsHyperbolaWithAC1EccentricBranch) {
  // Closed forms (Hill 1938): f_v(v) = (1 + v)/(1 - v/a) for -1 < v <= 0, 0 at v <= -1, 1 at
  // v = 0; eccentric branch E - (E - 1)·exp(-c·v) with the concentric slope 1 + 1/a at 0
  // (checked by one-sided differences, h = 1e-7, tolerance √h), rising to E.
  const auto& L = law();
  const double a = L.hill_a, E = L.eccentric_max;
  ASSERT_GT(a, 0);
  ASSERT_GT(E, 1);
  EXPECT_EQ(muscle_law::forceVelocity(L, 0.0), 1.0);
  EXPECT_EQ(muscle_law::forceVelocity(L, -1.0), 0.0);
  EXPECT_EQ(muscle_law::forceVelocity(L, -1.5), 0.0);
  for (double v : {-0.9, -0.5, -0.25, -0.01})
    EXPECT_TRUE(near(muscle_law::forceVelocity(L, v), (1 + v) / (1 - v / a), 1e-15, 1e-14)) << v;
  const double c = (1 + 1 / a) / (E - 1);
  for (double v : {0.01, 0.2, 1.0, 3.0})
    EXPECT_TRUE(near(muscle_law::forceVelocity(L, v), E - (E - 1) * std::exp(-c * v), 1e-15, 1e-14))
        << v;
  EXPECT_TRUE(near(muscle_law::forceVelocity(L, 50.0), E, 1e-9));
  const double h = 1e-7;
  const double left = (muscle_law::forceVelocity(L, 0.0) - muscle_law::forceVelocity(L, -h)) / h;
  const double right = (muscle_law::forceVelocity(L, h) - muscle_law::forceVelocity(L, 0.0)) / h;
  EXPECT_TRUE(near(left, 1 + 1 / a, std::sqrt(h)));
  EXPECT_TRUE(near(right, 1 + 1 / a, std::sqrt(h)));
  for (double v = -0.99; v < 2.0; v += 0.01)
    EXPECT_LT(muscle_law::forceVelocity(L, v), muscle_law::forceVelocity(L, v + 0.01))
        << "monotone at " << v;
}

TEST(MuscleLaw, PassiveForceLengthIsTheToeThenLinearThenLeashCurve) {
  // Closed form (MuscleLawSpec): 0 below the slack strain; slope·(x - t(1 - e^{-x/t})) for
  // x = e - slack > 0; plus slope·(e^{k y} - 1 - k y)/k beyond the leash, y = x - leash.
  // C1 at the slack strain and at the leash onset (one-sided differences, h = 1e-7, tol √h).
  const auto& L = law();
  const double s0 = L.passive_slack_strain, t = L.passive_toe_strain, k = L.leash_exponent;
  EXPECT_EQ(muscle_law::passiveForceLength(L, s0 - 0.1), 0.0);
  EXPECT_EQ(muscle_law::passiveForceLength(L, s0), 0.0);
  for (double x : {0.5 * t, 2 * t, 0.5 * (L.leash_strain + t)}) {
    if (x >= L.leash_strain) continue;
    EXPECT_TRUE(near(muscle_law::passiveForceLength(L, s0 + x),
                     L.passive_slope * (x - t * (1 - std::exp(-x / t))), 1e-15, 1e-12))
        << x;
  }
  for (double y : {0.01, 0.05, 0.1}) {
    const double x = L.leash_strain + y;
    const double expected =
        L.passive_slope * (x - t * (1 - std::exp(-x / t)) + (std::exp(k * y) - 1 - k * y) / k);
    EXPECT_TRUE(near(muscle_law::passiveForceLength(L, s0 + x), expected, 1e-15, 1e-12)) << y;
  }
  const double h = 1e-7;
  EXPECT_TRUE(
      near((muscle_law::passiveForceLength(L, s0 + h) - muscle_law::passiveForceLength(L, s0)) / h,
           0.0, std::sqrt(h) * L.passive_slope));
  const double el = s0 + L.leash_strain;
  const double dl =
      (muscle_law::passiveForceLength(L, el) - muscle_law::passiveForceLength(L, el - h)) / h;
  const double dr =
      (muscle_law::passiveForceLength(L, el + h) - muscle_law::passiveForceLength(L, el)) / h;
  EXPECT_TRUE(near(dr, dl, std::sqrt(h) * L.passive_slope));
}

TEST(MuscleLaw, EnergyIntegralsEqualQuadratureOfTheForceCurves) {
  // Oracle: Simpson quadrature (2000 intervals, error ≪ 1e-10 for these smooth pieces) of
  // f_l from far below the peak (10 widths: e^{-100} negligible) and of f_p from the slack
  // strain (integrated piecewise at the leash onset, where f_p is only C1).
  const auto& L = law();
  const double lo = L.active_peak_strain - 10 * L.active_width;
  for (double e : {-0.3, -0.1, 0.0, 0.1, 0.3}) {
    const double q =
        simpson([&](double x) { return muscle_law::activeForceLength(L, x); }, lo, e, 2000);
    EXPECT_TRUE(near(muscle_law::activeForceLengthIntegral(L, e), q, 1e-10, 1e-9)) << e;
  }
  const double s0 = L.passive_slack_strain, el = s0 + L.leash_strain;
  auto fp = [&](double x) { return muscle_law::passiveForceLength(L, x); };
  EXPECT_EQ(muscle_law::passiveForceLengthIntegral(L, s0 - 0.05), 0.0);
  for (double e : {s0 + 0.02, s0 + 0.5 * L.leash_strain, el + 0.03, el + 0.1}) {
    const double q =
        e <= el ? simpson(fp, s0, e, 2000) : simpson(fp, s0, el, 2000) + simpson(fp, el, e, 2000);
    EXPECT_TRUE(near(muscle_law::passiveForceLengthIntegral(L, e), q, 1e-10, 1e-9)) << e;
  }
}

// ---- the dynamic torque map against finite differences ---------------------------------

TEST(Elements, DynamicTorqueAffineMatchesFiniteDifferences) {
  // torqueAffine at a moving state (force-velocity on, restraint damping on): A·a + b must be
  // the evaluated torque, and A's columns its derivative in each strand's innervation.
  // Oracle: central differences of evaluate() in a_j, h = 1e-6, tolerance √h relative to the
  // largest column (exact up to round-off for uniform strands; a linearisation at a_ref for
  // serial segments, which the differences are taken at).
  for (const char* file :
       {"normal_idealized.urdf", "normal_idealized_segmented.urdf", "normal_physiological.urdf"}) {
    const OrbitMechanics mech(loadModel(file));
    const Model& m = mech.model();
    OrbitPose pose = testPose(mech, ElementKind::Strand);
    OrbitRates rates;
    rates.w_HG_H = Eigen::Vector3d(3.0, -5.0, 8.0);  // rad/s, mid-saccade
    rates.pulley_v_mm_s.assign(m.pulleys.size(), 2.0);
    rates.pulley_vel_mm_s.assign(m.pulleys.size(), Eigen::Vector3d(1.0, -1.0, 0.5));
    const EvaluationOptions opt;  // everything on
    const auto a = testInnervation(m);
    Eigen::MatrixXd A;
    Eigen::Vector3d b;
    mech.torqueAffine(pose, rates, opt, A, b, &a);
    const Eigen::Vector3d tau = mech.evaluate(pose, rates, a, opt).globe_torque_H_mNmm;
    const Eigen::Map<const Eigen::VectorXd> av(a.data(), static_cast<Eigen::Index>(a.size()));
    const double h = 1e-6, scale = A.cwiseAbs().maxCoeff();
    ASSERT_GT(scale, 1.0) << file;
    EXPECT_TRUE(near((A * av + b - tau).norm(), 0, std::sqrt(h) * scale * 1e-3)) << file;
    for (std::size_t j = 0; j < a.size(); ++j) {
      auto up = a, dn = a;
      up[j] += h;
      dn[j] -= h;
      const Eigen::Vector3d fd = (mech.evaluate(pose, rates, up, opt).globe_torque_H_mNmm -
                                  mech.evaluate(pose, rates, dn, opt).globe_torque_H_mNmm) /
                                 (2 * h);
      EXPECT_TRUE(near((A.col(static_cast<Eigen::Index>(j)) - fd).norm(), 0, std::sqrt(h) * scale))
          << file << " strand " << m.strandNames()[j];
    }
  }
}

// ---- allocation-free evaluation --------------------------------------------------------

TEST(Elements, EvaluationIntoAReusedResultDoesNotAllocate) {
  // Oracle: a counting global operator new. After one evaluation has sized `out`, further
  // evaluations of the same model at other states allocate nothing (uniform strands; the
  // serial-segment solver allocates its per-segment strains).
  for (const char* file : {"normal_idealized.urdf", "normal_physiological.urdf"}) {
    const OrbitMechanics mech(loadModel(file));
    const Model& m = mech.model();
    OrbitPose pose = testPose(mech, ElementKind::Strand);
    OrbitRates rates;
    rates.w_HG_H = Eigen::Vector3d(1.0, 2.0, -3.0);
    rates.pulley_v_mm_s.assign(m.pulleys.size(), 1.0);
    rates.pulley_vel_mm_s.assign(m.pulleys.size(), Eigen::Vector3d(0.5, 0.0, -0.5));
    const auto a = testInnervation(m);
    OrbitEvaluation out;
    mech.evaluate(pose, rates, a, EvaluationOptions{}, out);
    const Eigen::Vector3d first = out.globe_torque_H_mNmm;
    const OrbitPose other = [&] {
      OrbitPose p = pose;
      p.q_HG = fickToQuaternion({-10, 5, 0}, m.eye);
      return p;
    }();
    g_allocations = 0;
    g_counting = true;
    mech.evaluate(other, rates, a, EvaluationOptions{}, out);
    mech.evaluate(pose, rates, a, EvaluationOptions{}, out);
    g_counting = false;
    EXPECT_EQ(g_allocations.load(), 0) << file;
    EXPECT_EQ(out.globe_torque_H_mNmm, first)
        << file << ": the reused result differs from a fresh one";
  }
}
