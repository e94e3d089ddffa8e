// strabo simulate: forward dynamics for an innervation time series.
#include <cmath>
#include <sstream>

#include "cli/command.hpp"
#include "cli/common.hpp"
#include "cli/model_args.hpp"
#include "cli/motion_plot.hpp"
#include "core/csv.hpp"
#include "core/error.hpp"
#include "core/input_text.hpp"
#include "core/log.hpp"
#include "plant/equilibrium.hpp"
#include "plant/plant.hpp"
#include "results/results.hpp"

namespace strabo::cli {
namespace {

/// A repeated time row is a jump: the second row takes effect kJumpS after the first (the
/// integrator stops at both, so the step is resolved exactly; CHOSEN 1 µs, three orders of
/// magnitude below the plant's fastest time constant, the ~1 ms of the orbital restraint and
/// muscle force-velocity damping).
constexpr double kJumpS = 1e-6;

/// Reads t_s plus a_<strand> or a_<muscle> columns; missing strands stay tonic.
PiecewiseLinearInnervation readInnervationCsv(const Model& model, const std::string& path, double max_rows) {
  const CsvTable t = readCsv(path);
  if (static_cast<double>(t.rows.size()) > max_rows)
    throw UsageError("--max-rows: '" + path + "' has " + std::to_string(t.rows.size()) +
                     " rows, over the cap (raise it with --max-rows)");
  const std::size_t tcol = [&] {
    try {
      return t.column("t_s");
    } catch (const Error&) {
      throw Error("'" + path + "' has no t_s column (time in seconds)");
    }
  }();
  const auto strands = model.strandNames();
  const auto tonic = model.tonicInnervation();
  // Two columns for one strand ("a_LR" and "a_LR_GL") are an error naming both.
  const std::vector<int> colOf = strandColumns(t, strands, "a_", {"t_s"}, path);
  std::vector<double> times;
  std::vector<std::vector<double>> values;
  for (std::size_t r = 0; r < t.rows.size(); ++r) {
    const auto& row = t.rows[r];
    double time = row[tcol];
    if (!std::isfinite(time))
      throw Error("'" + path + "' row " + std::to_string(r + 2) + ": t_s is not a finite number");
    if (!times.empty() && time == t.rows[r - 1][tcol]) {
      if (r + 1 < t.rows.size() && t.rows[r + 1][tcol] == time)
        throw Error("'" + path + "' row " + std::to_string(r + 2) + ": t_s = " + std::to_string(time) +
                    " appears three times or more (a jump is two rows with the same time)");
      time = times.back() + kJumpS;
      if (r + 1 < t.rows.size() && !(t.rows[r + 1][tcol] > time))
        throw Error("'" + path + "' row " + std::to_string(r + 3) + ": the row after a jump must come more than 1 µs later");
    }
    times.push_back(time);
    std::vector<double> a = tonic;
    for (std::size_t i = 0; i < strands.size(); ++i)
      if (colOf[i] >= 0) a[i] = row[static_cast<std::size_t>(colOf[i])];
    values.push_back(std::move(a));
  }
  if (times.empty()) throw Error("'" + path + "' has no data rows");
  try {
    return PiecewiseLinearInnervation(times, values);
  } catch (const Error& e) {
    throw Error("'" + path + "': " + e.what());
  }
}

int runSimulate(int argc, char** argv) {
  CLI::App app("Forward dynamics: integrate the plant (Simbody) under an innervation time series, "
               "starting from the forward equilibrium of the series' first row (or of the tonic "
               "innervation with --from-primary).",
               "strabo simulate");
  ModelArgs margs;
  RunLimits limits;
  std::string innervation, out, plot, integrator = "rk-merson";
  double duration = -1, accuracy = 1e-6, dt = 1e-3;
  addModelArgs(app, margs);
  app.add_option("--innervation", innervation,
                 "CSV: t_s, then a_<strand> (a_LR_GL) or a_<muscle> (a_LR) columns; linear "
                 "interpolation, held after the last row; two rows with the same time are a step "
                 "(the second applies from 1 µs later); absent strands stay tonic")->required();
  app.add_option("--duration", duration, "seconds (default: the CSV's last time)")->check(finiteIn(0, 1e5, true));
  app.add_option("--accuracy", accuracy, "integrator accuracy, in [1e-12, 1e-2]")
      ->default_val(1e-6)->check(finiteIn(1e-12, 1e-2));
  app.add_option("--integrator", integrator, "rk-merson | cpodes")->default_val("rk-merson")
      ->check(oneOf({"rk-merson", "cpodes"}));
  app.add_option("--sample", dt, "output interval (s), in [1e-6, 1]")->default_val(1e-3)->check(finiteIn(1e-6, 1));
  addOutputOption(app, "--out", out, "trajectory CSV (default: standard output)", {"csv"});
  addOutputOption(app, "--plot", plot, "PNG or SVG figure (position, speed, innervation)", {"png", "svg"});
  addRunLimits(app, limits);
  app.footer("Example:\n  printf 't_s,a_LR,a_MR\\n0,0.0847,0.0752\\n0.01,0.3,0\\n0.2,0.3,0\\n' > step.csv\n"
             "  strabo simulate models/normal_idealized.urdf --innervation step.csv --out traj.csv\n"
             "A true step: printf 't_s,a_LR\\n0,0.0847\\n0.01,0.0847\\n0.01,0.3\\n0.2,0.3\\n' > jump.csv\n"
             "Columns: t_s,horizontal_deg,vertical_deg,torsion_deg,qw,qx,qy,qz,a_<strand>...");
  return runApp(app, argc, argv, [&] {
    const Model model = loadModel(margs);
    const auto source = readInnervationCsv(model, innervation, limits.max_rows);
    const auto bps = source.breakpoints();
    const double t0 = bps.front();
    if (duration < 0) duration = bps.back() - t0;
    if (!(duration > 0)) throw UsageError("--duration must be given: the CSV spans no time");
    checkRunSize(limits, duration, dt, "the simulation");
    const Plant plant(model);
    std::vector<double> a0;
    source.innervationAt(t0, a0);
    const EquilibriumResult eq = solveEquilibrium(plant.mechanics(), a0);
    PlantState init;
    init.t_s = t0;
    init.pose = eq.pose;
    init.rates.pulley_v_mm_s.assign(eq.pose.pulley_s_mm.size(), 0.0);
    SimulationOptions opt;
    opt.accuracy = accuracy;
    opt.sample_interval_s = dt;
    if (integrator == "cpodes") opt.integrator = IntegratorKind::CPodes;
    Progress progress("simulate", 1000);
    opt.progress = [&](double t, double T) { progress.update(static_cast<long>(1000 * t / T)); };
    const SimulationResult r = plant.simulate(source, init, duration, opt);
    progress.finish();
    if (r.samples.size() < 2)
      throw Error("the simulation produced " + std::to_string(r.samples.size()) + " samples");
    const CsvTable table = trajectoryTable(model, r.samples);
    writeOrPrint(out, csvText(table));
    if (!plot.empty()) plotMotion(plot, motionTable(model, r.samples), "simulate " + innervation);
    const auto& last = table.rows.back();
    std::ostringstream sm;
    sm << "simulated " << duration << " s (" << r.samples.size() << " samples, " << r.integrator_steps
       << " integrator steps); final position " << last[1] << ", " << last[2] << " deg, torsion " << last[3] << " deg";
    summary(sm.str());
    logInfo("simulated " + std::to_string(duration) + " s in " + std::to_string(r.integrator_steps) + " steps");
    return 0;
  });
}

}  // namespace
STRABO_COMMAND("simulate", "forward dynamics for an innervation time series (Simbody)", &runSimulate);
}  // namespace strabo::cli
