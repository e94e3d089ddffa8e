// CSV time series: a header row and numeric rows, written atomically.
#pragma once
#include <string>
#include <vector>

namespace strabo {

struct CsvTable {
  std::vector<std::string> columns;
  std::vector<std::vector<double>> rows;
  /// Index of a column. @throws Error if absent.
  std::size_t column(const std::string& name) const;
};

/// Writes with up to `precision` significant digits. @throws Error on failure.
void writeCsvAtomic(const std::string& path, const CsvTable& table, int precision = 10);

/// Reads a numeric CSV with a header row. @throws Error naming file, line and column, and for
/// a column name that appears twice (naming both positions).
CsvTable readCsv(const std::string& path);

/// Same, from text; `source` names it in messages.
CsvTable readCsvFromString(const std::string& text, const std::string& source);

/// Maps columns "<prefix><key>" to strands: key is a strand name ("LR_GL", "IO") or a muscle,
/// which stands for each of its strands ("LR" = "LR_GL" and "LR_OL"). Columns listed in
/// `ignore` are skipped. Returns, per strand, its column index or -1.
/// @throws Error naming `source` for a column that names no strand, and naming both columns
/// when two give the same strand ("a_LR" and "a_LR_GL", or "a_LR" twice).
std::vector<int> strandColumns(const CsvTable& table, const std::vector<std::string>& strands,
                               const std::string& prefix, const std::vector<std::string>& ignore,
                               const std::string& source);

}  // namespace strabo
