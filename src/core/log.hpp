// Minimal levelled logging to stderr (the CLI's --log-level sets it), and a terminal
// progress bar for long runs (drawn only when stderr is a terminal).
#pragma once
#include <chrono>
#include <string>

namespace strabo {

enum class LogLevel { Error = 0, Warning = 1, Info = 2, Debug = 3 };

void setLogLevel(LogLevel level);
LogLevel logLevel();
/// Parses "error|warning|info|debug". @throws Error otherwise.
LogLevel parseLogLevel(const std::string& name);

void logError(const std::string& msg);
void logWarning(const std::string& msg);
void logInfo(const std::string& msg);
void logDebug(const std::string& msg);

/// Counts warnings emitted since the last reset (strict modes and tests use this).
int warningCount();
void resetWarningCount();

/// Progress on stderr for runs over 2 s: a bar "label [#####     ] 52%" on a terminal, a
/// plain line "label: 52% (12 s)" every 5 s otherwise (logs, pipes). Silent below
/// --log-level warning and for runs that end within 2 s. finish() (or the destructor) ends it.
class Progress {
 public:
  Progress(std::string label, long total);
  ~Progress();
  void update(long done);
  void finish();

 private:
  std::string label_;
  long total_;
  int last_percent_ = -1;
  bool active_;
  bool tty_;
  std::chrono::steady_clock::time_point start_;
  double last_line_s_ = 0;
  bool finished_ = false;
  static constexpr double kQuietSeconds = 2.0, kLineSeconds = 5.0;
};

}  // namespace strabo
