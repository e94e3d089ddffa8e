// The CLI contract every subcommand follows, and the helpers that implement it:
//  - exit 0 ok, 1 runtime failure (bad file, unreachable target, no convergence, unwritable
//    output), 2 usage error (unknown or missing option, malformed or out-of-range value);
//  - every option checked before any computation: numbers finite and in range (validators
//    below), output paths (addOutputOption: extension, existing writable directory, no two
//    outputs on one file), unknown options answered with "did you mean";
//  - all outputs of a command committed together when it succeeds (core/io.hpp
//    OutputTransaction), none on failure; temporaries removed on SIGINT/SIGTERM;
//  - standard output checked: a failed write (disk full, closed pipe) fails the run;
//  - a human summary on standard error (summary()), printed after the outputs;
//  - --help with an example, --version, --log-level.
#pragma once
#include <CLI/CLI.hpp>

#include <array>
#include <chrono>
#include <functional>
#include <string>
#include <vector>

#include "api/limits.hpp"
#include "core/error.hpp"

namespace strabo {
struct FixationTarget;
}

namespace strabo::cli {

/// Exit codes: 0 ok, 1 runtime error (bad file, unreachable target, no convergence),
/// 2 usage error (bad or missing options).
constexpr int kExitError = 1;
constexpr int kExitUsage = 2;

/// A malformed or out-of-range option value found after parsing (exit 2). Any strabo::Error
/// whose message starts with the name of one of the command's options ("--grid: ...") is
/// treated the same way, so library messages about a value are usage errors too.
class UsageError : public Error {
 public:
  explicit UsageError(const std::string& what) : Error(what) {}
};

/// The program's version (CMake project version).
const char* version();

/// The candidate closest to `word` (edit distance at most 2, or `word` a unique prefix), or ""
/// for the "did you mean" of unknown commands and options.
std::string suggest(const std::string& word, const std::vector<std::string>& candidates);

/// Rewrites "--opt -20,5" into "--opt=-20,5" so negative coordinates work in both forms.
std::vector<std::string> joinNegativeValues(int argc, char** argv);

/// Adds --log-level to an app.
void addLogLevelOption(CLI::App& app, std::string& level);

/// Parses and runs a CLI11 app, then calls `body` inside an output transaction. Handles
/// --help, --version, unknown options (with a suggestion), usage errors (exit 2), output-path
/// checks, strabo::Error / std::exception (exit 1), standard-output write errors and the
/// summary lines.
int runApp(CLI::App& app, int argc, char** argv, const std::function<int()>& body);

/// Writes `text` to `path` atomically (committed with the command's other outputs), or, if
/// `path` is empty, to standard output once the command has succeeded.
void writeOrPrint(const std::string& path, const std::string& text);

/// A line of the human summary, printed on standard error after the outputs are written
/// (unless --log-level error).
void summary(const std::string& line);

// ---- option values -----------------------------------------------------------------------

/// "a,b" -> {a, b} and "x,y,z" -> {x, y, z}; finite numbers only. @throws UsageError.
std::array<double, 2> parsePair(const std::string& text, const std::string& option);
std::array<double, 3> parseTriple(const std::string& text, const std::string& option);
double parseNumber(const std::string& text, const std::string& option);

/// --gaze H,V (parseGaze) and --torsion listing | free | DEG (|DEG| <= 45) as a fixation
/// target. @throws UsageError naming the option.
FixationTarget parseFixationTarget(const std::string& gaze, const std::string& torsion);

/// "NxM" (e.g. 3x3, 5x1): N columns (horizontal) by M rows (vertical), each in [lo, hi].
/// @throws UsageError for any other form ("3", "3x3x3", "0x0", "3x").
std::pair<int, int> parseGrid(const std::string& text, const std::string& option, int lo, int hi);

/// An H,V gaze (eye-relative Fick degrees) checked to lie off the Fick singularity:
/// |H| <= 90, |V| < 90. @throws UsageError.
std::array<double, 2> parseGaze(const std::string& text, const std::string& option);

/// Validators: finite numbers in [lo, hi] (closed), or (lo, hi] with `open_low`. NaN and inf
/// always fail. The message names the range.
CLI::Validator finiteIn(double lo, double hi, bool open_low = false);
/// The same for one of the ranges the CLI and the Python module share (api/limits.hpp).
CLI::Validator finiteIn(const api::Range& range);
/// One of `choices` exactly.
CLI::Validator oneOf(std::vector<std::string> choices);

/// `--neural-map plant|model` of the Listing's-law commands (default plant): the saccade
/// generator's map learnt on the plant it drives, or one map on the model file's own pulleys.
void addNeuralMapOption(CLI::App& app, std::string& from);

/// `--innervation least-effort|reciprocal|reciprocal-hyperbola` (default least-effort): how a
/// normal eye shares a gaze among its muscles (fixate, and the clinic's normal counterpart).
void addInnervationRuleOption(CLI::App& app, std::string& rule);

/// A warning when an orientation (unit quaternion with scalar part `qw`) lies further from
/// primary position than kOculomotorRangeLimitDeg (60 deg, core/rotation.hpp), else "".
std::string outsideOculomotorRange(double qw, const std::string& what);

// ---- outputs -----------------------------------------------------------------------------

/// Adds an output-file option. Before the command runs, a given path must end in one of
/// `extensions` (empty: any; exit 2 otherwise) and its directory must exist and be writable
/// (exit 1). `directory`: the option names a directory the command creates (its parent must
/// exist).
CLI::Option* addOutputOption(CLI::App& app, const std::string& flag, std::string& path,
                             const std::string& help, std::vector<std::string> extensions = {},
                             bool directory = false);

// ---- bounded work ------------------------------------------------------------------------

/// Caps on simulated time and on time-series rows (--max-duration, --max-rows).
struct RunLimits {
  /// CHOSEN: 60 s of simulated time, far beyond any movement of the dissertation (saccades
  /// and pursuit cycles last 0.05-10 s), yet bounded: about a minute of computing per
  /// simulated second under inverse control.
  double max_duration_s = 60;
  /// CHOSEN: one million rows (about 100 MB of CSV), 1000 s at the default 1 ms sampling.
  double max_rows = 1e6;
};
void addRunLimits(CLI::App& app, RunLimits& limits);
/// @throws UsageError if `duration_s` exceeds the cap or duration/sample exceeds the rows.
void checkRunSize(const RunLimits& limits, double duration_s, double sample_s,
                  const std::string& what);

/// Progress for a run whose length is unknown in advance: after 2 s, on standard error, the
/// elapsed time (redrawn on a terminal, a line every 5 s otherwise), from a background thread.
class Heartbeat {
 public:
  explicit Heartbeat(std::string label);
  ~Heartbeat();
  Heartbeat(const Heartbeat&) = delete;
  Heartbeat& operator=(const Heartbeat&) = delete;
  void stop();

 private:
  struct Impl;
  Impl* impl_;
};

}  // namespace strabo::cli
