// File I/O helpers. Every output strabo writes goes through AtomicOutput or writeFileAtomic:
// the data is written to a temporary file beside the target and renamed into place only when
// complete, so a failing command never leaves a half-written file.
#pragma once
#include <string>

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
  /// Renames the temporary file onto path(). @throws Error if it does not exist or fails.
  void commit();

 private:
  std::string path_;
  std::string temp_;
  bool committed_ = false;
};

/// Lower-case file extension without the dot ("obj", "gz" for x.nii.gz).
std::string fileExtension(const std::string& path);

}  // namespace strabo
