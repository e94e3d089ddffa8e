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
/// The text writeCsvAtomic writes.
std::string csvText(const CsvTable& table, int precision = 10);

/// Reads a numeric CSV with a header row. @throws Error naming file, line and column.
CsvTable readCsv(const std::string& path);

}  // namespace strabo
