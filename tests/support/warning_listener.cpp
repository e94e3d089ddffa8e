// Compiled into every test executable (strabo_test_support's interface source): installs the
// listener of fail_on_warning.hpp, so a warning that strabo logs during a test fails that test
// unless the test expects it (strabo::test::ExpectWarnings).
#include "fail_on_warning.hpp"

namespace strabo::test::detail {
// Odr-use of the inline variable keeps the listener's installation in this executable.
[[maybe_unused]] const bool* const kListenerUsed = &kWarningListenerInstalled;
}  // namespace strabo::test::detail
