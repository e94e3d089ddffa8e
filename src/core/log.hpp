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

/// Counts warnings emitted since the last reset (strict modes and tests use this).
int warningCount();
void resetWarningCount();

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
