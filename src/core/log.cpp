#include "core/log.hpp"

#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cstdio>

#include "core/error.hpp"

namespace strabo {

namespace {
std::atomic<int> g_level{static_cast<int>(LogLevel::Warning)};
std::atomic<int> g_warnings{0};
void emit(const char* tag, const std::string& msg) {
  std::fprintf(stderr, "strabo: %s%s\n", tag, msg.c_str());
}
}  // namespace

void setLogLevel(LogLevel level) { g_level = static_cast<int>(level); }
LogLevel logLevel() { return static_cast<LogLevel>(g_level.load()); }

LogLevel parseLogLevel(const std::string& name) {
  if (name == "error") return LogLevel::Error;
  if (name == "warning") return LogLevel::Warning;
  if (name == "info") return LogLevel::Info;
  if (name == "debug") return LogLevel::Debug;
  throw Error("unknown log level '" + name + "' (expected error, warning, info or debug)");
}

void logError(const std::string& msg) { emit("error: ", msg); }
void logWarning(const std::string& msg) {
  ++g_warnings;
  if (g_level >= static_cast<int>(LogLevel::Warning)) emit("warning: ", msg);
}
void logInfo(const std::string& msg) {
  if (g_level >= static_cast<int>(LogLevel::Info)) emit("", msg);
}
void logDebug(const std::string& msg) {
  if (g_level >= static_cast<int>(LogLevel::Debug)) emit("debug: ", msg);
}
int warningCount() { return g_warnings; }
void resetWarningCount() { g_warnings = 0; }

Progress::Progress(std::string label, long total)
    : label_(std::move(label)),
      total_(total > 0 ? total : 1),
      active_(g_level >= static_cast<int>(LogLevel::Warning)),
      tty_(::isatty(STDERR_FILENO) != 0),
      start_(std::chrono::steady_clock::now()) {}

Progress::~Progress() { finish(); }

void Progress::update(long done) {
  if (!active_ || finished_) return;
  const int pct = static_cast<int>(100.0 * static_cast<double>(done) / static_cast<double>(total_));
  const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
  if (s < kQuietSeconds) return;  // short runs stay silent
  if (tty_) {
    if (pct == last_percent_) return;
    const int width = 30;
    const int filled = std::max(0, std::min(width, pct * width / 100));
    std::fprintf(stderr, "\r%s [%.*s%*s] %3d%%", label_.c_str(), filled,
                 "##############################", width - filled, "", pct);
  } else {
    if (last_percent_ >= 0 && s < last_line_s_ + kLineSeconds) return;
    std::fprintf(stderr, "%s: %d%% (%.0f s)\n", label_.c_str(), pct, s);
    last_line_s_ = s;
  }
  last_percent_ = pct;
  std::fflush(stderr);
}

void Progress::finish() {
  if (!active_ || finished_) return;
  finished_ = true;
  if (last_percent_ < 0) return;
  const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
  if (tty_) std::fprintf(stderr, " %.1f s\n", s);
  else std::fprintf(stderr, "%s: done (%.1f s)\n", label_.c_str(), s);
  std::fflush(stderr);
}

}  // namespace strabo
