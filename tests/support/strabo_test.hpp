// Shared test support: the one tolerance helper every numerical test uses, and paths.
#pragma once
#include <gtest/gtest.h>

#include <cmath>
#include <sstream>
#include <string>

#include "model/model.hpp"

namespace strabo::test {

/// |actual - expected| <= abs_tol + rel_tol * |expected|. Reports both numbers and the
/// tolerance on failure. Use through EXPECT_TRUE(near(...)).
inline ::testing::AssertionResult near(double actual, double expected, double abs_tol,
                                       double rel_tol = 0.0) {
  const double err = std::abs(actual - expected);
  const double tol = abs_tol + rel_tol * std::abs(expected);
  if (std::isfinite(actual) && err <= tol) return ::testing::AssertionSuccess();
  std::ostringstream os;
  os << "actual " << actual << " vs expected " << expected << ": error " << err
     << " exceeds tolerance " << tol << " (abs " << abs_tol << ", rel " << rel_tol << ")";
  return ::testing::AssertionFailure() << os.str();
}

/// Path of a file in the source tree (tests run with the source dir as working dir).
inline std::string sourcePath(const std::string& rel) {
  return std::string(STRABO_SOURCE_DIR) + "/" + rel;
}

/// The orbital restraint as Sklavos et al. 2005's plant (Vision Res 45:1525; the globe's
/// return after horizontal displacement fitted by four exponentials, time constants 0.012,
/// 0.099, 0.46 and 7.8 s, the two long ones holding 25 % of the compliance): the model file's
/// first element (13 ms) and three relaxation elements. The abstract gives no split within
/// the two pairs: CHOSEN equal shares, 0.375 / 0.375 / 0.125 / 0.125, and the whole plant's
/// fractions put on the restraint alone (at zero innervation the restraint's 0.5 gf/° is most
/// of the plant's stiffness; Sklavos et al.'s Fig. 9 assumes 0.45 gf/° orbital tissue against
/// 0.03 gf/° of passive muscle). Every static result is unchanged (the chain's static
/// stiffness is the element's).
inline Model withSklavos2005RestraintChain(Model m) {
  m.globe.restraint.relaxation = {{0.375, 0.099}, {0.125, 0.46}, {0.125, 7.8}};
  return m;
}

/// Path of the built CLI.
inline std::string cliPath() { return std::string(STRABO_BINARY_DIR) + "/strabo"; }

}  // namespace strabo::test
