// Running the built `strabo` command from a test: its exit code and what it wrote to stderr.
#pragma once
#include <sys/wait.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>

#include "strabo_test.hpp"

namespace strabo::test {

struct CliRun {
  int code;         ///< exit status (WEXITSTATUS)
  std::string err;  ///< everything written to stderr
  std::string out;  ///< everything written to stdout (runCliCapturing only)
};

namespace detail {
inline std::string slurpAndRemove(const std::filesystem::path& p) {
  std::string text;
  {
    std::ifstream in(p, std::ios::binary);
    text.assign(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
  }
  std::filesystem::remove(p);
  return text;
}
inline CliRun run(const std::string& args, const std::string& tag, bool capture_stdout) {
  namespace fs = std::filesystem;
  const std::string stem = "strabo_" + tag + "_" + std::to_string(::getpid());
  const fs::path errfile = fs::temp_directory_path() / (stem + ".err");
  const fs::path outfile = fs::temp_directory_path() / (stem + ".out");
  const std::string cmd = cliPath() + " " + args + " > " +
                          (capture_stdout ? outfile.string() : std::string("/dev/null")) + " 2> " +
                          errfile.string();
  const int status = std::system(cmd.c_str());
  CliRun r{WEXITSTATUS(status), slurpAndRemove(errfile), ""};
  if (capture_stdout) r.out = slurpAndRemove(outfile);
  return r;
}
}  // namespace detail

/// Runs `strabo ARGS` through the shell with stdout discarded. `tag` keeps the capture files
/// of one test binary apart from another's when CTest runs them in parallel.
inline CliRun runCli(const std::string& args, const std::string& tag) {
  return detail::run(args, tag, false);
}

/// The same, with stdout captured too.
inline CliRun runCliCapturing(const std::string& args, const std::string& tag) {
  return detail::run(args, tag, true);
}

}  // namespace strabo::test
