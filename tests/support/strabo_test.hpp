// Shared test support: the one tolerance helper every numerical test uses, and paths.
#pragma once
#include <gtest/gtest.h>

#include <cmath>
#include <sstream>
#include <string>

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

/// Path of the built CLI.
inline std::string cliPath() { return std::string(STRABO_BINARY_DIR) + "/strabo"; }

}  // namespace strabo::test
