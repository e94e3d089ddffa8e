// Clinic: palsies, surgery and binocular alignment against clinical patterns (each cited).
#include <cmath>

#include "clinic/clinic.hpp"
#include "core/error.hpp"
#include "model/urdf.hpp"
#include "strabo_test.hpp"

using namespace strabo;
using namespace strabo::clinic;
using strabo::test::near;

namespace {
const Model& base() {
  static const Model m = readModel(test::sourcePath("models/normal_idealized.urdf"));
  return m;
}
/// Right eye affected (with `f`), left eye normal; both normal references unmodified.
BinocularSetup setup(const std::function<Model(Model)>& right = {}, const std::function<Model(Model)>& left = {}) {
  BinocularSetup s;
  s.right_normal = modelForEye(base(), EyeSide::Right);
  s.left_normal = modelForEye(base(), EyeSide::Left);
  s.right = right ? right(s.right_normal) : s.right_normal;
  s.left = left ? left(s.left_normal) : s.left_normal;
  s.affected = EyeSide::Right;
  return s;
}
Model soPalsy(Model m) { return applyPalsy(m, "SO=0"); }
}  // namespace

TEST(Clinic, TwoNormalEyesAreAlignedEverywhere) {
  // Issue target: both eyes normal → zero deviation (≤ 0.05°), with either eye fixing.
  const BinocularSetup s = setup();
  for (EyeSide fix : {EyeSide::Left, EyeSide::Right})
    for (double r : {-20.0, 0.0, 20.0})
      for (double u : {-20.0, 0.0, 20.0}) {
        const Deviation d = deviationAt(s, fix, r, u);
        EXPECT_LT(std::abs(d.horizontal_deg), 0.05);
        EXPECT_LT(std::abs(d.vertical_deg), 0.05);
        EXPECT_LT(std::abs(d.torsion_deg), 0.05);
      }
}

TEST(Clinic, RightSuperiorObliquePalsyPattern) {
  // von Noorden & Campos; Wei §5.4.1 (Fig 5.15, monkey data of Quaia et al. 2008): right
  // hypertropia, greatest in left-and-down gaze (the SO's field of action), with excyclotorsion.
  const BinocularSetup s = setup(soPalsy);
  double worst = -1, wr = 0, wu = 0;
  for (double r : {-20.0, 0.0, 20.0})
    for (double u : {-20.0, 0.0, 20.0}) {
      const Deviation d = deviationAt(s, EyeSide::Left, r, u);
      EXPECT_GT(d.vertical_deg, 0.3) << r << "," << u;
      if (d.vertical_deg > worst) { worst = d.vertical_deg; wr = r; wu = u; }
      if (u <= 0) EXPECT_GT(d.torsion_deg, 1.0) << r << "," << u;  // excyclo
    }
  EXPECT_EQ(wr, -20.0);
  EXPECT_EQ(wu, -20.0);
  const Deviation primary = deviationAt(s, EyeSide::Left, 0, 0);
  EXPECT_GT(primary.vertical_deg, 1.0);
  EXPECT_GT(primary.torsion_deg, 1.0);
}

TEST(Clinic, AbducensPalsyEsotropiaIncreasesTowardsTheParesis) {
  // von Noorden & Campos: sixth-nerve palsy → esotropia, incomitant, largest in gaze towards
  // the paretic side.
  const BinocularSetup s = setup([](Model m) { return applyPalsy(m, "CN6"); });
  const double left = deviationAt(s, EyeSide::Left, -20, 0).horizontal_deg;
  const double mid = deviationAt(s, EyeSide::Left, 0, 0).horizontal_deg;
  const double right = deviationAt(s, EyeSide::Left, 20, 0).horizontal_deg;
  EXPECT_GT(left, 0.5);
  EXPECT_GT(mid, left);
  EXPECT_GT(right, mid);
}

TEST(Clinic, SoTuckWithYokeIrRecessionHalvesTheHypertropia) {
  // Wei Fig 5.18: for a right SO palsy, a right SO tuck of 5 mm with a recession of the left
  // (yoke) IR of 3.5 mm at least halves the primary vertical deviation; recessing the right
  // IR instead makes the hypertropia worse.
  const double before = deviationAt(setup(soPalsy), EyeSide::Left, 0, 0).vertical_deg;
  const double after = deviationAt(setup([](Model m) { return applySurgery(soPalsy(m), "SO", "tuck", 5); },
                                         [](Model m) { return applySurgery(m, "IR", "recess", 3.5); }),
                                   EyeSide::Left, 0, 0).vertical_deg;
  const double wrong = deviationAt(setup([](Model m) { return applySurgery(soPalsy(m), "IR", "recess", 3.5); }),
                                   EyeSide::Left, 0, 0).vertical_deg;
  EXPECT_LT(std::abs(after), 0.5 * before) << "before " << before << " after " << after;
  EXPECT_GT(wrong, before);
}

TEST(Clinic, MrRecessionAndLrResectionShiftTowardsExo) {
  // Parks' dose–response (docs/reference/anatomy.md §10.4): MR recession and LR resection correct
  // esotropia, i.e. shift a normal eye's alignment towards exo. Here 4 mm each.
  for (const auto& [muscle, op] : {std::pair<std::string, std::string>{"MR", "recess"}, {"LR", "resect"}}) {
    const auto s = setup([&](Model m) { return applySurgery(m, muscle, op, 4); });
    const Deviation d = deviationAt(s, EyeSide::Left, 0, 0);
    EXPECT_LT(d.horizontal_deg, -1.0) << muscle << " " << op;
  }
}

TEST(Clinic, SurgeryGeometry) {
  // Closed forms: a recession moves the insertion along the globe by its arc length; a
  // resection shortens the relaxed length; a tuck the tendon; a transposition moves towards
  // the other insertion.
  const Model m = modelForEye(base(), EyeSide::Right);
  const double R = m.globe.radius_mm;
  const Model r = applySurgery(m, "MR", "recess", 5);
  const double arc = R * std::acos(m.muscle("MR").insertion_mm.normalized().dot(r.muscle("MR").insertion_mm.normalized()));
  EXPECT_TRUE(near(arc, 5.0, 1e-9));
  EXPECT_LT(r.muscle("MR").insertion_mm.y(), m.muscle("MR").insertion_mm.y());  // moved back
  EXPECT_TRUE(near(applySurgery(m, "LR", "resect", 6).muscle("LR").relaxed_length_mm, 36.2 - 6, 1e-12));
  EXPECT_TRUE(near(applySurgery(m, "SO", "tuck", 5).muscle("SO").tendon_length_mm, 20.0 - 5, 1e-12));
  const Model t = applySurgery(m, "SR", "transpose-LR", 4);
  const auto dist = [&](const Model& x) {
    return std::acos(x.muscle("SR").insertion_mm.normalized().dot(x.muscle("LR").insertion_mm.normalized()));
  };
  EXPECT_TRUE(near(R * (dist(m) - dist(t)), 4.0, 1e-9));
  EXPECT_THROW(applySurgery(m, "SR", "transpose-LR", 40), Error);
  EXPECT_THROW(applySurgery(m, "MR", "staple", 3), Error);
  EXPECT_THROW(parseSurgery("right:MR:recess"), Error);
  EXPECT_THROW(applyPalsy(m, "CN7"), Error);
}

TEST(Clinic, LeftEyePalsyIsTheMirrorOfTheRight) {
  // Equivalent-model oracle: a left SO palsy (right eye fixing) at head gaze (r, u) deviates
  // exactly as a right SO palsy (left eye fixing) at (-r, u).
  BinocularSetup L;
  L.right_normal = L.right = modelForEye(base(), EyeSide::Right);
  L.left_normal = modelForEye(base(), EyeSide::Left);
  L.left = applyPalsy(L.left_normal, "SO=0");
  L.affected = EyeSide::Left;
  const BinocularSetup R = setup(soPalsy);
  for (double r : {-20.0, 20.0})
    for (double u : {-20.0, 0.0}) {
      const Deviation dl = deviationAt(L, EyeSide::Right, r, u), dr = deviationAt(R, EyeSide::Left, -r, u);
      EXPECT_TRUE(near(dl.horizontal_deg, dr.horizontal_deg, 1e-3));
      EXPECT_TRUE(near(dl.vertical_deg, dr.vertical_deg, 1e-3));
      EXPECT_TRUE(near(dl.torsion_deg, dr.torsion_deg, 1e-3));
    }
}
