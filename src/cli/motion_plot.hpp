// The standard figure of a movement: position, speed and innervation against time.
#pragma once
#include <string>

#include "core/csv.hpp"

namespace strabo::cli {
/// Writes a three-panel PNG/SVG from a motionTable (see results.hpp). @throws Error.
void plotMotion(const std::string& path, const CsvTable& table, const std::string& title);
}  // namespace strabo::cli
