// strabo::Error: the one exception type for user-facing errors (bad files, bad values,
// unreachable targets, non-converging solvers). Messages name the file/element and what was
// expected; the CLI prints them and exits non-zero.
#pragma once
#include <stdexcept>
#include <string>

namespace strabo {

class Error : public std::runtime_error {
 public:
  explicit Error(const std::string& what) : std::runtime_error(what) {}
};

}  // namespace strabo
