// The results layer: the quantities the commands report (Listing-plane thickness, pulley
// side-slip, hypothesis comparison) against closed forms, and the writers' fields.
#include <gtest/gtest.h>

#include <cmath>

#include "control/fixation.hpp"
#include "core/error.hpp"
#include "core/rotation.hpp"
#include "core/units.hpp"
#include "model/urdf.hpp"
#include "results/analysis.hpp"
#include "results/results.hpp"
#include "strabo_test.hpp"

using namespace strabo;

namespace {
const double kPi = 3.14159265358979323846;
double sd(const std::vector<double>& v) {  // population SD, two-pass: the oracle
  double m = 0;
  for (double x : v) m += x;
  m /= static_cast<double>(v.size());
  double s = 0;
  for (double x : v) s += (x - m) * (x - m);
  return std::sqrt(s / static_cast<double>(v.size()));
}
}  // namespace

TEST(Results, ListingPlaneThicknessIsThePopulationSdOfTorsion) {
  // Closed form: {1, -1, 3, -3} has mean 0 and SD sqrt((1 + 1 + 9 + 9) / 4) = sqrt(5).
  const TorsionSpread s = listingPlaneThickness(std::vector<double>{1, -1, 3, -3});
  EXPECT_EQ(s.count, 4u);
  EXPECT_NEAR(s.mean_deg, 0.0, 1e-15);
  EXPECT_NEAR(s.thickness_deg, std::sqrt(5.0), 1e-14);
  EXPECT_DOUBLE_EQ(s.max_abs_deg, 3.0);
  // A constant offset is a shifted plane, not a thick one.
  const TorsionSpread c = listingPlaneThickness(std::vector<double>{2.5, 2.5, 2.5});
  EXPECT_NEAR(c.thickness_deg, 0.0, 1e-15);
  EXPECT_DOUBLE_EQ(c.mean_deg, 2.5);
  EXPECT_THROW(listingPlaneThickness(std::vector<double>{}), Error);
}

TEST(Results, ListingPlaneThicknessFromOrientationsUsesTheTorsionalComponent) {
  // Orientations with rotation vectors (x, t_i, z): the torsional component is t_i exactly
  // (y is the primary line of sight), whatever the horizontal/vertical parts.
  const std::vector<double> t_deg{0.0, 1.5, -0.5, 2.0, -3.0, 0.25};
  std::vector<Eigen::Quaterniond> right, left;
  for (std::size_t i = 0; i < t_deg.size(); ++i) {
    const Eigen::Vector3d r(0.3 * std::sin(i), t_deg[i] * kPi / 180, -0.2 * std::cos(i));
    right.push_back(rotationVectorToQuaternion(r));
    left.push_back(mirrorQuaternion(right.back()));
  }
  const TorsionSpread s = listingPlaneThickness(right, EyeSide::Right);
  EXPECT_NEAR(s.thickness_deg, sd(t_deg), 1e-10);
  EXPECT_NEAR(s.max_abs_deg, 3.0, 1e-10);
  // Mirror symmetry: the left eye's mirror-image orientations have the same plane.
  const TorsionSpread l = listingPlaneThickness(left, EyeSide::Left);
  EXPECT_NEAR(l.thickness_deg, s.thickness_deg, 1e-12);
  EXPECT_NEAR(l.mean_deg, s.mean_deg, 1e-12);
}

TEST(Results, PulleySideSlipSplitsTheDisplacement) {
  const Eigen::Vector3d p0(1, 2, 3), p(1.5, 1, 3.2);  // displacement (0.5, -1, 0.2)
  // Path along the antero-posterior axis: across-path = transverse = (0.5, ., 0.2).
  PulleyShift s = pulleySideSlip(p0, p, Eigen::Vector3d(0, 2, 0));
  EXPECT_NEAR((s.displacement_mm - Eigen::Vector3d(0.5, -1, 0.2)).norm(), 0, 1e-15);
  EXPECT_DOUBLE_EQ(s.ap_travel_mm, -1.0);
  EXPECT_NEAR((s.transverse_xz_mm - Eigen::Vector2d(0.5, 0.2)).norm(), 0, 1e-15);
  EXPECT_NEAR((s.across_path_mm - Eigen::Vector3d(0.5, 0, 0.2)).norm(), 0, 1e-15);
  // An oblique path t = (1, 1, 0)/√2: d·t = -0.5/√2, so across = d - (d·t) t = (0.75, -0.75, 0.2).
  s = pulleySideSlip(p0, p, Eigen::Vector3d(1, 1, 0));
  EXPECT_NEAR((s.across_path_mm - Eigen::Vector3d(0.75, -0.75, 0.2)).norm(), 0, 1e-14);
  EXPECT_NEAR(s.across_path_mm.dot(Eigen::Vector3d(1, 1, 0)), 0, 1e-14);
  // No path direction: the whole displacement.
  s = pulleySideSlip(p0, p, Eigen::Vector3d::Zero());
  EXPECT_NEAR((s.across_path_mm - s.displacement_mm).norm(), 0, 1e-15);
}

TEST(Results, IdealizedPulleysSlipAlongTheirAxis) {
  // Idealized pulleys are prismatic: the shift between two poses is (s - s0)·axis exactly, and
  // its across-path part is perpendicular to the muscle's primary path.
  const Model model = readModel(test::sourcePath("models/normal_idealized.urdf"));
  const OrbitMechanics mech(model);
  const OrbitPose p0 = mech.staticPose(Eigen::Quaterniond::Identity(), model.tonicInnervation());
  FixationTarget t;
  t.horizontal_deg = 20;
  t.vertical_deg = 10;
  const FixationResult r = solveFixation(mech, t);
  const auto shifts = musclePulleyShifts(mech, p0, r.achieved.pose);
  ASSERT_GE(shifts.size(), 4u);  // at least the four recti
  const auto paths0 = mech.paths(p0);
  bool moved = false;
  for (const auto& s : shifts) {
    const auto k = static_cast<std::size_t>(s.pulley);
    const auto& spec = model.pulleys[k];
    if (spec.kind != PulleyKind::Idealized) continue;
    const Eigen::Vector3d expected =
        (r.achieved.pose.pulley_s_mm[k] - p0.pulley_s_mm[k]) * spec.axis;
    EXPECT_NEAR((s.shift.displacement_mm - expected).norm(), 0, 1e-12) << s.muscle;
    EXPECT_NEAR(s.shift.ap_travel_mm, expected.y(), 1e-12) << s.muscle;
    std::size_t m = 0;
    while (model.muscles[m].name != s.muscle) ++m;
    const Eigen::Vector3d dir = (paths0[m].points_mm[2] - paths0[m].points_mm[0]).normalized();
    EXPECT_NEAR(s.shift.across_path_mm.dot(dir), 0, 1e-12) << s.muscle;
    moved = moved || expected.norm() > 0.01;
  }
  // Non-vacuity only: the suspended rings travel < 0.25 mm over +-30 deg (test_pulleys).
  EXPECT_TRUE(moved) << "a 20,10 deg gaze moves some pulley by more than 0.01 mm";
}

TEST(Results, GazeGridSpansTheRangeRowByRow) {
  const auto g = gazeGrid(3, 2, 20);
  const std::vector<std::pair<double, double>> expected{{-20, -20}, {0, -20}, {20, -20},
                                                        {-20, 20},  {0, 20},  {20, 20}};
  EXPECT_EQ(g, expected);
  EXPECT_EQ(gazeGrid(1, 1, 20), (std::vector<std::pair<double, double>>{{0, 0}}));
}

TEST(Results, HypothesisComparisonReportsItsOwnPoints) {
  // The summary numbers are the closed-form mean, max and SD of the per-gaze values.
  const Model model = readModel(test::sourcePath("models/normal_idealized.urdf"));
  const auto gazes = gazeGrid(2, 2, 15);
  int calls = 0;
  const HypothesisComparison c =
      compareHypothesis(model, "idealized", gazes, [&](int k) { calls = k; });
  EXPECT_EQ(calls, 4);
  ASSERT_EQ(c.points.size(), 4u);
  double sum = 0, mx = 0;
  std::vector<double> tors;
  for (const auto& p : c.points) {
    sum += p.effort;
    mx = std::max(mx, p.effort);
    tors.push_back(p.free_listing_torsion_deg);
    EXPECT_GT(p.effort, 0);
  }
  EXPECT_NEAR(c.mean_effort, sum / 4, 1e-15);
  EXPECT_DOUBLE_EQ(c.max_effort, mx);
  EXPECT_NEAR(c.free_torsion.thickness_deg, sd(tors), 1e-12);
  const Json j = hypothesisJson(c);
  EXPECT_EQ(j["fixations"].size(), 4u);
  EXPECT_NEAR(j["listing_plane_thickness_deg"].get<double>(), c.free_torsion.thickness_deg, 5e-5);
  EXPECT_TRUE(j["fixations"][0]["pulleys"].contains("LR"));
}

TEST(Results, FixationJsonHasTheDocumentedFields) {
  const Model model = readModel(test::sourcePath("models/normal_idealized.urdf"));
  const OrbitMechanics mech(model);
  FixationTarget t;
  t.horizontal_deg = -10;
  const Json j = fixationJson(mech, solveFixation(mech, t));
  for (const char* k :
       {"target", "target_quaternion", "achieved", "quaternion", "innervation", "muscles",
        "pulleys", "error_deg", "converged", "innervation_lower_bound", "solver"})
    EXPECT_TRUE(j.contains(k)) << k;
  EXPECT_NEAR(j["achieved"]["horizontal_deg"].get<double>(), -10, 0.05);
}
