// File I/O helpers. Every output strabo writes goes through AtomicOutput or writeFileAtomic:
// the data is written to a temporary file beside the target and renamed into place only when
// complete, so a failing command never leaves a half-written file.
//
// Outputs of one command are committed together: while an output transaction is open
// (OutputTransaction, opened by the CLI around each command), a finished AtomicOutput is only
// staged; OutputTransaction::commit() renames every staged file once the command has
// succeeded, and an abandoned transaction removes them, so a command that fails after writing
// its first file leaves every existing output untouched. Live temporaries are also removed
// when the process is stopped by SIGINT or SIGTERM (installTemporaryCleanupOnSignals).
#pragma once
#include <string>
#include <utility>
#include <vector>

namespace strabo {

/// Reads a whole file. @throws Error naming the path if it cannot be read.
std::string readFile(const std::string& path);

/// Writes `data` to `path` atomically (temp file + rename). Creates no directories.
/// @throws Error naming the path on failure.
void writeFileAtomic(const std::string& path, const std::string& data);

/// For writers that need a file name (PNG/SVG libraries, OpenCV): write to tempPath(), then
/// commit(). If commit() is never called, the destructor removes the temporary file.
class AtomicOutput {
 public:
  explicit AtomicOutput(std::string path);
  ~AtomicOutput();
  AtomicOutput(const AtomicOutput&) = delete;
  AtomicOutput& operator=(const AtomicOutput&) = delete;
  const std::string& tempPath() const { return temp_; }
  const std::string& path() const { return path_; }
  /// Renames the temporary file onto path() (or stages it in the open OutputTransaction).
  /// @throws Error if it does not exist or the rename fails.
  void commit();

 private:
  std::string path_;
  std::string temp_;
  bool committed_ = false;
};

/// Collects the finished outputs of one command and renames them all at the end. At most one
/// is open at a time (the innermost wins); without one, AtomicOutput::commit() renames at once.
class OutputTransaction {
 public:
  OutputTransaction();
  ~OutputTransaction();  ///< removes every staged temporary not committed
  OutputTransaction(const OutputTransaction&) = delete;
  OutputTransaction& operator=(const OutputTransaction&) = delete;
  /// Renames every staged temporary onto its path. @throws Error naming the first that fails
  /// (the temporaries not yet renamed are removed).
  void commit();
  /// Final paths staged so far, in order.
  std::vector<std::string> staged() const;

 private:
  friend class AtomicOutput;
  friend std::string readablePath(const std::string& path);
  void stage(const std::string& temp, const std::string& path);
  std::vector<std::pair<std::string, std::string>> staged_;  ///< (temporary, final path)
  OutputTransaction* previous_ = nullptr;
};

/// Where the content of `path` is now: the temporary of an output staged in the open
/// OutputTransaction (written, not yet renamed), else `path` itself. For code that reads back
/// an output the same command wrote (e.g. a mosaic of the overlays).
std::string readablePath(const std::string& path);

/// SIGINT and SIGTERM remove every live temporary of this process, then end it as the
/// signal would. Idempotent.
void installTemporaryCleanupOnSignals();

/// Removes every live temporary now (for exit paths that bypass destructors, e.g. a library
/// that calls exit()). Async-signal-safe.
void removeLiveTemporaries() noexcept;

/// Lower-case file extension without the dot ("obj", "gz" for x.nii.gz).
std::string fileExtension(const std::string& path);

}  // namespace strabo
