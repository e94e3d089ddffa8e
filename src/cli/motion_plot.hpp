// The standard figures of the commands: a movement (position, speed and innervation against
// time), a static state (gaze and muscle forces) and pulley positions at a gaze.
#pragma once
#include <string>

#include "core/csv.hpp"
#include "core/json.hpp"

namespace strabo::cli {
/// Writes a three-panel PNG/SVG from a motionTable (see results.hpp). @throws Error.
void plotMotion(const std::string& path, const CsvTable& table, const std::string& title);

/// Two panels from a state block (stateJson: achieved, muscles): the achieved gaze on a
/// ±50° chart, and each muscle's total, active and passive force (gf) by muscle.
void plotState(const std::string& path, const Json& state, const std::string& title);

/// Pulley positions (pulleys.<M>.position_mm) at a gaze against primary position, in the
/// coronal (x-z) and sagittal (y-z) planes of the head frame.
void plotPulleys(const std::string& path, const Json& primary_pulleys, const Json& gaze_pulleys,
                 const std::string& title);
}  // namespace strabo::cli
