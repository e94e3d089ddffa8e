// Pulley hypotheses on one anatomy (fixed vs idealized).
#include <cmath>

#include "control/fixation.hpp"
#include "core/error.hpp"
#include "model/urdf.hpp"
#include "strabo_test.hpp"

using namespace strabo;

TEST(Pulleys, FixedPulleysStayPutAndIdealizedOnesSlide) {
  // Closed form: a fixed pulley is a point of the orbit (displacement 0 in every gaze); an
  // idealized one slides to where the path's two halves make equal angles with its rod, so in
  // vertical gaze the horizontal recti's rings move (modeling-notes.md).
  const Model base = readModel(test::sourcePath("models/normal_idealized.urdf"));
  FixationTarget t;
  t.vertical_deg = 20;
  const OrbitMechanics fixed(withPulleyHypothesis(base, "fixed")), ideal(withPulleyHypothesis(base, "idealized"));
  const auto rf = solveFixation(fixed, t), ri = solveFixation(ideal, t);
  EXPECT_LT(rf.error_deg, 0.1);
  EXPECT_LT(ri.error_deg, 0.1);
  for (double s : rf.achieved.pose.pulley_s_mm) EXPECT_EQ(s, 0.0);
  double moved = 0;
  for (double s : ri.achieved.pose.pulley_s_mm) moved = std::max(moved, std::abs(s));
  EXPECT_GT(moved, 0.01);
  // The hypotheses give different least-effort innervations on the same anatomy.
  double diff = 0;
  for (std::size_t m = 0; m < 6; ++m) diff += std::abs(rf.muscle_innervation[m] - ri.muscle_innervation[m]);
  EXPECT_GT(diff, 1e-3);
  EXPECT_THROW(withPulleyHypothesis(base, "physiological"), Error);
}
