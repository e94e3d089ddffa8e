#include "cli/common.hpp"

#include <cmath>
#include <cstdlib>
#include <iostream>
#include <sstream>

#include "core/error.hpp"
#include "core/io.hpp"
#include "core/log.hpp"

namespace strabo::cli {

std::vector<std::string> joinNegativeValues(int argc, char** argv) {
  std::vector<std::string> out;
  for (int i = 0; i < argc; ++i) {
    std::string a = argv[i];
    const bool long_opt = a.size() > 2 && a.rfind("--", 0) == 0 && a.find('=') == std::string::npos;
    if (long_opt && i + 1 < argc) {
      const std::string next = argv[i + 1];
      if (next.size() > 1 && next[0] == '-' &&
          (std::isdigit(static_cast<unsigned char>(next[1])) || next[1] == '.')) {
        out.push_back(a + "=" + next);
        ++i;
        continue;
      }
    }
    out.push_back(a);
  }
  return out;
}

void addLogLevelOption(CLI::App& app, std::string& level) {
  app.add_option("--log-level", level, "error|warning|info|debug")->default_val("warning");
}

int runApp(CLI::App& app, int argc, char** argv, const std::function<int()>& body) {
  std::vector<std::string> args = joinNegativeValues(argc, argv);
  std::vector<std::string> rev(args.rbegin(), args.rend() - 1);  // CLI11 wants reversed, no argv[0]
  try {
    app.parse(rev);
  } catch (const CLI::CallForHelp&) {
    std::cout << app.help();
    return 0;
  } catch (const CLI::ParseError& e) {
    std::cerr << app.get_name() << ": " << e.what() << "\n(run with --help for usage)\n";
    return kExitUsage;
  }
  try {
    return body();
  } catch (const strabo::Error& e) {
    std::cerr << app.get_name() << ": error: " << e.what() << "\n";
    return kExitError;
  } catch (const std::exception& e) {
    std::cerr << app.get_name() << ": internal error: " << e.what() << "\n";
    return kExitError;
  }
}

void writeOrPrint(const std::string& path, const std::string& text) {
  if (path.empty()) std::cout << text;
  else writeFileAtomic(path, text);
}

namespace {
template <std::size_t N>
std::array<double, N> parseNumbers(const std::string& text, const std::string& option) {
  std::array<double, N> v{};
  std::stringstream ss(text);
  std::string cell;
  std::size_t n = 0;
  while (std::getline(ss, cell, ',')) {
    if (n >= N) break;
    char* end = nullptr;
    v[n] = std::strtod(cell.c_str(), &end);
    if (cell.empty() || *end != '\0' || !std::isfinite(v[n]))
      throw Error(option + ": '" + cell + "' is not a number (expected " + std::to_string(N) +
                  " comma-separated numbers, e.g. " + (N == 2 ? "-20,5" : "1.5,-30,2") + ")");
    ++n;
  }
  if (n != N || std::count(text.begin(), text.end(), ',') != static_cast<long>(N - 1))
    throw Error(option + ": '" + text + "' must be " + std::to_string(N) +
                " comma-separated numbers");
  return v;
}
}  // namespace

std::array<double, 2> parsePair(const std::string& text, const std::string& option) {
  return parseNumbers<2>(text, option);
}
std::array<double, 3> parseTriple(const std::string& text, const std::string& option) {
  return parseNumbers<3>(text, option);
}
double parseNumber(const std::string& text, const std::string& option) {
  return parseNumbers<1>(text, option)[0];
}

}  // namespace strabo::cli
