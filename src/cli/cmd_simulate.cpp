// strabo simulate: forward dynamics for an innervation time series.
#include <cmath>

#include "cli/command.hpp"
#include "cli/common.hpp"
#include "cli/model_args.hpp"
#include "core/csv.hpp"
#include "core/input_text.hpp"
#include "core/error.hpp"
#include "core/log.hpp"
#include "plant/equilibrium.hpp"
#include "plant/plant.hpp"
#include "results/results.hpp"

namespace strabo::cli {
namespace {

/// Reads t_s plus a_<strand> or a_<muscle> columns; missing strands stay tonic.
PiecewiseLinearInnervation readInnervationCsv(const Model& model, const std::string& path) {
  const CsvTable t = readCsv(path);
  const std::size_t tcol = [&] {
    try {
      return t.column("t_s");
    } catch (const Error&) {
      throw Error("'" + path + "' has no t_s column (time in seconds)");
    }
  }();
  const auto strands = model.strandNames();
  const auto tonic = model.tonicInnervation();
  const std::vector<int> colOf = strandColumns(t, strands, "a_", {"t_s"}, path);
  std::vector<double> times;
  std::vector<std::vector<double>> values;
  for (const auto& row : t.rows) {
    times.push_back(row[tcol]);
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
  std::string innervation, out, integrator = "rk-merson";
  double duration = -1, accuracy = 1e-6, dt = 1e-3;
  addModelArgs(app, margs);
  app.add_option("--innervation", innervation,
                 "CSV: t_s, then a_<strand> (a_LR_GL) or a_<muscle> (a_LR) columns; linear "
                 "interpolation, held after the last row; absent strands stay tonic")->required();
  app.add_option("--duration", duration, "seconds (default: the CSV's last time)");
  app.add_option("--accuracy", accuracy, "integrator accuracy")->default_val(1e-6);
  app.add_option("--integrator", integrator, "rk-merson | cpodes")->default_val("rk-merson");
  app.add_option("--sample", dt, "output interval (s)")->default_val(1e-3);
  app.add_option("--out", out, "trajectory CSV")->required();
  app.footer("Example:\n  printf 't_s,a_LR,a_MR\\n0,0.0847,0.0752\\n0.01,0.3,0\\n0.2,0.3,0\\n' > step.csv\n"
             "  strabo simulate models/normal_idealized.urdf --innervation step.csv --out traj.csv\n"
             "Columns: t_s,horizontal_deg,vertical_deg,torsion_deg,qw,qx,qy,qz,a_<strand>...");
  return runApp(app, argc, argv, [&] {
    const Model model = loadModel(margs);
    const auto source = readInnervationCsv(model, innervation);
    const auto bps = source.breakpoints();
    const double t0 = bps.front();
    if (duration < 0) duration = bps.back() - t0;
    if (!(duration > 0)) throw Error("--duration must be positive (the CSV spans no time)");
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
    else if (integrator != "rk-merson") throw Error("--integrator must be rk-merson or cpodes");
    Progress progress("simulate", 1000);
    opt.progress = [&](double t, double T) { progress.update(static_cast<long>(1000 * t / T)); };
    const SimulationResult r = plant.simulate(source, init, duration, opt);
    progress.finish();
    writeCsvAtomic(out, trajectoryTable(model, r.samples));
    logInfo("simulated " + std::to_string(duration) + " s in " + std::to_string(r.integrator_steps) + " steps");
    return 0;
  });
}

}  // namespace
STRABO_COMMAND("simulate", "forward dynamics for an innervation time series (Simbody)", &runSimulate);
}  // namespace strabo::cli
