// Model files: reading, validation messages, round trip, mirror, shipped-model checks.
#include <cmath>
#include <cstdlib>
#include <string>

#include "core/error.hpp"
#include "core/io.hpp"
#include "core/log.hpp"
#include "model/urdf.hpp"
#include "plant/mechanics.hpp"
#include "strabo_test.hpp"

using namespace strabo;
using strabo::test::near;
using strabo::test::sourcePath;

namespace {
const std::string kDefault = "models/normal_idealized.urdf";

std::string errorOf(const std::string& file, bool strict = false) {
  try {
    ReadOptions o;
    o.strict = strict;
    readModel(sourcePath(file), o);
  } catch (const Error& e) {
    return e.what();
  }
  return "";
}
}  // namespace

TEST(ModelFiles, DefaultModelReadsWithoutWarnings) {
  resetWarningCount();
  const Model m = readModel(sourcePath(kDefault));
  EXPECT_EQ(warningCount(), 0);
  EXPECT_EQ(m.eye, EyeSide::Right);
  EXPECT_EQ(m.muscles.size(), 6u);
  EXPECT_EQ(m.pulleys.size(), 4u);
  EXPECT_TRUE(near(m.globe.radius_mm, 12.43, 1e-12));
  EXPECT_TRUE(near(m.globe.mass_kg, 0.0075, 1e-15));
  EXPECT_EQ(m.strandNames().size(), 10u);
  EXPECT_EQ(m.strandNames().front(), "LR_GL");
  EXPECT_EQ(m.strandNames().back(), "IO");
}

TEST(ModelFiles, StandardUrdfToolAcceptsShippedModels) {
  // liburdfdom-tools' check_urdf is installed by scripts/setup.
  const std::string cmd = "check_urdf " + sourcePath(kDefault) + " > /dev/null 2>&1";
  EXPECT_EQ(std::system(cmd.c_str()), 0);
}

TEST(ModelFiles, WriteThenReadIsIdentical) {
  const Model a = readModel(sourcePath(kDefault));
  const std::string text = writeModelToString(a);
  const Model b = readModelFromString(text, "round-trip");
  EXPECT_EQ(writeModelToString(b), text);
  ASSERT_EQ(a.muscles.size(), b.muscles.size());
  for (std::size_t i = 0; i < a.muscles.size(); ++i) {
    EXPECT_EQ(a.muscles[i].name, b.muscles[i].name);
    EXPECT_TRUE(near((a.muscles[i].insertion_mm - b.muscles[i].insertion_mm).norm(), 0, 1e-9));
    EXPECT_TRUE(near(a.muscles[i].max_force_mN, b.muscles[i].max_force_mN, 1e-9, 1e-9));
  }
  for (std::size_t i = 0; i < a.pulleys.size(); ++i)
    EXPECT_TRUE(near((a.pulleys[i].position_mm - b.pulleys[i].position_mm).norm(), 0, 1e-9));
  EXPECT_TRUE(near(b.globe.restraint.damping_mNmms_per_rad, a.globe.restraint.damping_mNmms_per_rad, 1e-9, 1e-9));
}

TEST(ModelFiles, PulleyAxesAreTheMuscleTangentInPrimaryPosition) {
  // docs/reference/modeling.md: d ∝ û(next) − û(previous) makes primary position a pulley equilibrium.
  const Model m = readModel(sourcePath(kDefault));
  const OrbitMechanics mech(m);
  OrbitPose pose;
  pose.pulley_s_mm.assign(m.pulleys.size(), 0.0);
  const auto paths = mech.paths(pose);
  for (std::size_t k = 0; k < m.muscles.size(); ++k) {
    const auto& mu = m.muscles[k];
    if (mu.via.empty() || !mu.via[0].is_pulley) continue;
    const auto& pts = paths[k].points_mm;
    const Eigen::Vector3d t = ((pts[2] - pts[1]).normalized() - (pts[0] - pts[1]).normalized()).normalized();
    const Eigen::Vector3d d = m.pulley(mu.via[0].name).axis;
    EXPECT_LT(std::acos(std::min(1.0, t.dot(d))) * 180 / M_PI, 0.5) << mu.name;
    // And the idealized pulley is in equilibrium there.
    const auto s = mech.equilibratePulleys(Eigen::Quaterniond::Identity());
    EXPECT_LT(std::abs(s[static_cast<std::size_t>(m.pulleyIndex(mu.via[0].name))]), 0.05) << mu.name;
  }
}

TEST(ModelFiles, MalformedModelsGiveTheirDocumentedErrors) {
  const std::vector<std::pair<std::string, std::string>> cases = {
      {"bad_unknown_muscle.urdf", "unknown muscle name 'XO'"},
      {"bad_missing_field.urdf", "missing required attribute 'relaxed_length_mm'"},
      {"bad_negative_length.urdf", "tendon_length_mm must be a positive finite number, got -1"},
      {"bad_zero_length.urdf", "relaxed_length_mm must be a positive finite number, got 0"},
      {"bad_insertion_off_globe.urdf", "insertion is not on the globe"},
      {"bad_nan.urdf", "attribute 'max_force_gf' = 'nan' is not a finite number"},
      {"bad_format_version.urdf", "unknown format_version 99"},
      {"bad_missing_muscle.urdf", "required muscle 'IO' is missing"},
      {"bad_xml.urdf", "is not a valid URDF document"},
  };
  for (const auto& [file, msg] : cases) {
    const std::string err = errorOf("tests/data/" + file);
    EXPECT_NE(err.find(msg), std::string::npos) << file << ": got '" << err << "'";
    EXPECT_NE(err.find(file), std::string::npos) << "message should name the file: " << err;
  }
  const std::string err = errorOf("tests/data/no_such_file.urdf");
  EXPECT_NE(err.find("cannot read"), std::string::npos) << err;
}

TEST(ModelFiles, UnknownExtensionElementsWarnOrFailWhenStrict) {
  resetWarningCount();
  EXPECT_NO_THROW(readModel(sourcePath("tests/data/warn_unknown_element.urdf")));
  EXPECT_EQ(warningCount(), 1);
  const std::string err = errorOf("tests/data/warn_unknown_element.urdf", true);
  EXPECT_NE(err.find("unknown element <surgeon_notes>"), std::string::npos) << err;
  EXPECT_NE(err.find("--strict"), std::string::npos) << err;
}

TEST(ModelFiles, LeftEyeIsTheMirrorImage) {
  const Model r = readModel(sourcePath(kDefault));
  const Model l = modelForEye(r, EyeSide::Left);
  EXPECT_EQ(l.eye, EyeSide::Left);
  for (std::size_t i = 0; i < r.muscles.size(); ++i) {
    EXPECT_EQ(l.muscles[i].insertion_mm.x(), -r.muscles[i].insertion_mm.x());
    EXPECT_EQ(l.muscles[i].origin_mm.y(), r.muscles[i].origin_mm.y());
  }
  const Model rr = mirrorModel(l);
  EXPECT_EQ(writeModelToString(rr), writeModelToString(r));
  // The left model written to a file reads back as a left eye.
  EXPECT_EQ(readModelFromString(writeModelToString(l), "left").eye, EyeSide::Left);
}
