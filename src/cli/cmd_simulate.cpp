// strabo simulate: forward dynamics for an innervation time series.
#include <cmath>

#include "api/api.hpp"
#include "cli/command.hpp"
#include "cli/common.hpp"
#include "cli/model_args.hpp"
#include "core/csv.hpp"
#include "core/error.hpp"
#include "core/log.hpp"
#include "plant/plant.hpp"
#include "results/results.hpp"

namespace strabo::cli {
namespace {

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
    const auto source = api::innervationSeries(model, readCsv(innervation), innervation);
    const Plant plant(model);
    Progress progress("simulate", 1000);
    const SimulationResult r = api::simulateSeries(plant, source, duration, accuracy, dt, integrator,
                                                   [&](double t, double T) { progress.update(static_cast<long>(1000 * t / T)); });
    progress.finish();
    writeCsvAtomic(out, trajectoryTable(model, r.samples));
    logInfo("simulated " + std::to_string(r.samples.empty() ? 0.0 : r.samples.back().t_s - r.samples.front().t_s) + " s in " + std::to_string(r.integrator_steps) + " steps");
    return 0;
  });
}

}  // namespace
STRABO_COMMAND("simulate", "forward dynamics for an innervation time series (Simbody)", &runSimulate);
}  // namespace strabo::cli
