// Operations shared by the command-line tool and the Python bindings: each builds the same
// result a command writes (JSON documents, CSV tables), from library calls only. The commands
// parse their options, call these and write; the Python module converts the results to dicts
// and NumPy arrays. Field names and units are those of README "Result fields".
#pragma once
#include <functional>
#include <string>
#include <vector>

#include "clinic/clinic.hpp"
#include "control/fixation.hpp"
#include "control/saccade.hpp"
#include "core/csv.hpp"
#include "core/json.hpp"
#include "plant/mechanics.hpp"
#include "plant/plant.hpp"

namespace strabo::api {

/// `strabo info`: globe, muscles (strands, primary-position lengths, moment arms, on
/// directions), pulleys and the tonic residual torque. `file` is reported as "file".
Json infoJson(const Model& model, const std::string& file);

/// `strabo equilibrium` without "model"/"eye": the state block (achieved, quaternion,
/// innervation, muscles, pulleys) and "solver".
Json equilibriumJson(const OrbitMechanics& mech, const std::vector<double>& strand_a);

/// A fixation target from eye-relative Fick H, V and a torsion spec: "listing", "free" or a
/// Fick torsion in degrees. @throws Error naming `option` for a bad torsion.
FixationTarget fixationTarget(double horizontal_deg, double vertical_deg, const std::string& torsion,
                              const std::string& option = "--torsion");

/// `strabo fixate` without "model"/"eye": target, state block, error, bounds, solver.
Json fixationJson(const OrbitMechanics& mech, const FixationResult& r);

/// `strabo saccade --summary` without "model"/"eye"/"drive": main-sequence metrics, end
/// orientation, QP counts.
Json saccadeSummaryJson(const Model& model, const SaccadeRun& run);

/// `strabo pursuit`: the run, its CSV table (motion columns plus LR/MR thirds' stretch) and
/// its summary without "model"/"eye". `progress(t, T)` is called during the integration.
struct PursuitRun {
  CsvTable table;
  Json summary;
};
PursuitRun runPursuit(const Plant& plant, double amplitude_deg, double period_s, double cycles,
                      const std::string& axis,
                      const std::function<void(double, double)>& progress = nullptr,
                      QpMethod qp = QpMethod::Ipopt);

/// `strabo simulate`'s input: t_s plus a_<strand> or a_<muscle> columns (missing strands stay
/// tonic). `source` names the table in messages. @throws Error naming the bad column.
PiecewiseLinearInnervation innervationSeries(const Model& model, const CsvTable& table,
                                             const std::string& source);
/// Forward dynamics from the forward equilibrium of the series' first row, for `duration_s`
/// (< 0: to the last breakpoint). `integrator` rk-merson | cpodes.
SimulationResult simulateSeries(const Plant& plant, const PiecewiseLinearInnervation& series,
                                double duration_s, double accuracy, double sample_s,
                                const std::string& integrator,
                                const std::function<void(double, double)>& progress = nullptr);

/// `strabo hess`: the two eyes, the deviation of the non-fixing eye over a grid, and the JSON.
struct HessOptions {
  EyeSide affected = EyeSide::Right;
  std::string fixing = "healthy";  ///< right | left | healthy | affected
  int n = 3;                       ///< 3 or 5 (grid n x n)
  double range_deg = 20;
  std::string hering = "command";  ///< command | literal
  std::string pulleys;             ///< pulley hypothesis on both eyes ("" = the models')
};
struct HessRun {
  clinic::BinocularSetup setup;
  EyeSide fixing = EyeSide::Left;
  std::vector<clinic::Deviation> points;  ///< rows from the top, columns from the left
  Json json;  ///< without model, fellow_model, palsy, stiff, weak, surgery (the caller's names)
};
/// `apply(eye_model, affected)` applies the clinical flags to one eye (both eyes are passed;
/// pathologies act only on the affected one). `progress(done)` counts grid points.
HessRun runHess(const Model& base, const Model& fellow_base, const HessOptions& options,
                const std::function<Model(const Model&, EyeSide)>& apply,
                const std::function<void(long)>& progress = nullptr);
/// The deviations when `fixing` fixates each target of the options' grid.
std::vector<clinic::Deviation> hessField(const clinic::BinocularSetup& setup, EyeSide fixing,
                                         const HessOptions& options,
                                         const std::function<void(long)>& progress = nullptr);
/// The "points" array of the hess JSON.
Json hessPointsJson(const std::vector<clinic::Deviation>& points, EyeSide fixing);

}  // namespace strabo::api
