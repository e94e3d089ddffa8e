// Readers from in-memory text (the fuzzers, tests, and commands that map CSV columns), and the
// warning bookkeeping beside logWarning. Kept out of csv.hpp, mesh.hpp and log.hpp, which much
// of the tree includes.
#pragma once
#include <string>
#include <vector>

#include "core/csv.hpp"
#include "core/mesh.hpp"

namespace strabo {

/// readCsv from text; `source` names it in messages. A column name given twice is an error
/// naming both positions (readCsv applies the same rule).
CsvTable readCsvFromString(const std::string& text, const std::string& source);

/// Maps columns "<prefix><key>" to strands: key is a strand name ("LR_GL", "IO") or a muscle,
/// which stands for each of its strands ("LR" = "LR_GL" and "LR_OL"). Columns listed in
/// `ignore` are skipped. Returns, per strand, its column index or -1.
/// @throws Error naming `source` for a column that names no strand, and naming both columns
/// when two give the same strand ("a_LR" and "a_LR_GL", or "a_LR" twice).
std::vector<int> strandColumns(const CsvTable& table, const std::vector<std::string>& strands,
                               const std::string& prefix, const std::vector<std::string>& ignore,
                               const std::string& source);

/// readMesh from the file's bytes; `format` is "obj", "ply" or "stl"; `source` names it.
TriangleMesh readMeshFromString(const std::string& data, const std::string& format,
                                const std::string& source);

/// Repeated warnings are summarised: logWarning prints a message at most three times and at
/// most 100 warning lines in all; every warning is still counted (warningCount). This prints
/// the one line counting those not shown (also done at exit).
void flushWarningSummary();

/// Called with every warning message (after counting, before printing); nullptr removes it.
/// Tests install one to fail on unexpected warnings (tests/support/fail_on_warning.hpp).
using WarningObserver = void (*)(const std::string& msg);
void setWarningObserver(WarningObserver observer);

}  // namespace strabo
