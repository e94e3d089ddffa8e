// Helpers shared by the subcommands: CLI11 set-up with the common options, coordinate
// parsing, and the run wrapper that turns exceptions into messages and exit codes.
#pragma once
#include <CLI/CLI.hpp>

#include <array>
#include <functional>
#include <string>
#include <vector>

namespace strabo::cli {

/// Exit codes: 0 ok, 1 runtime error (bad file, unreachable target, no convergence),
/// 2 usage error (bad or missing options).
constexpr int kExitError = 1;
constexpr int kExitUsage = 2;

/// Rewrites "--opt -20,5" into "--opt=-20,5" so negative coordinates work in both forms.
std::vector<std::string> joinNegativeValues(int argc, char** argv);

/// Adds --log-level to an app.
void addLogLevelOption(CLI::App& app, std::string& level);

/// Parses and runs a CLI11 app built by `setup`, then calls `body`. Handles --help,
/// usage errors (exit 2) and strabo::Error / std::exception (exit 1) uniformly.
int runApp(CLI::App& app, int argc, char** argv, const std::function<int()>& body);

/// Writes `text` (JSON) to `path` atomically, or to standard output if `path` is empty.
void writeOrPrint(const std::string& path, const std::string& text);

/// "a,b" -> {a, b} and "x,y,z" -> {x, y, z}; finite numbers only. @throws Error.
std::array<double, 2> parsePair(const std::string& text, const std::string& option);
std::array<double, 3> parseTriple(const std::string& text, const std::string& option);
double parseNumber(const std::string& text, const std::string& option);

}  // namespace strabo::cli
