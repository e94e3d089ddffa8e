// Minimal levelled logging to stderr (the CLI's --log-level sets it), and a terminal
// progress bar for long runs (drawn only when stderr is a terminal).
#pragma once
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

/// Counts warnings emitted since the last reset (strict modes and tests use this). Every
/// warning is counted; repeats are summarised on stderr: a message is printed at most three
/// times and at most 100 warning lines in all, the rest reported as one count by
/// flushWarningSummary() (and at exit).
int warningCount();
void resetWarningCount();
void flushWarningSummary();

/// Called with every warning message (after counting, before printing); nullptr removes it.
/// Tests install one to fail on unexpected warnings.
using WarningObserver = void (*)(const std::string& msg);
void setWarningObserver(WarningObserver observer);

/// Progress bar on stderr: "label [#####     ] 52%". Silent when stderr is not a tty or the
/// log level is below Info. finish() (or the destructor) ends the line.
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
  bool finished_ = false;
};

}  // namespace strabo
