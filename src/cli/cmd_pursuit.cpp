// strabo pursuit: sinusoidal smooth pursuit under per-step inverse control.
#include <iostream>

#include "api/api.hpp"
#include "cli/command.hpp"
#include "cli/common.hpp"
#include "cli/model_args.hpp"
#include "cli/motion_plot.hpp"
#include "core/error.hpp"
#include "core/json.hpp"
#include "core/log.hpp"
#include "results/results.hpp"

namespace strabo::cli {
namespace {

int runPursuit(int argc, char** argv) {
  CLI::App app("Sinusoidal smooth pursuit about primary position (Listing's law), H(t) or "
               "V(t) = amplitude·sin(2πt/period), tracked by the per-step inverse (Wei Eq 5.1).",
               "strabo pursuit");
  ModelArgs margs;
  std::string axis = "horizontal", out, plot, summary;
  double amplitude = 20, period = 2, cycles = 1;
  addModelArgs(app, margs);
  app.add_option("--amplitude", amplitude, "deg")->default_val(20);
  app.add_option("--period", period, "s")->default_val(2);
  app.add_option("--cycles", cycles, "number of periods simulated")->default_val(1);
  app.add_option("--axis", axis, "horizontal | vertical")->default_val("horizontal");
  app.add_option("--out", out, "time series CSV")->required();
  std::string qp = "ipopt";
  app.add_option("--qp", qp, "per-step QP solver: ipopt (interior point) | active-set (exact, Eigen)")
      ->default_val("ipopt");
  app.add_option("--plot", plot, "PNG or SVG figure");
  app.add_option("--summary", summary, "JSON summary (default: stdout)");
  app.footer("Example:\n  strabo pursuit models/normal_idealized_segmented.urdf --amplitude 20 --period 2 --out pursuit.csv --plot pursuit.png\n"
             "Adds LR_/MR_{posterior,middle,anterior}_stretch columns (segment length over its primary-position\n"
             "length; with models/normal_idealized.urdf, whose strands are uniform, the three thirds stretch alike).");
  return runApp(app, argc, argv, [&] {
    const Model model = loadModel(margs);
    const Plant plant(model);
    Progress progress("pursuit", 1000);
    const api::PursuitRun run = api::runPursuit(plant, amplitude, period, cycles, axis, [&](double t, double T) {
      progress.update(static_cast<long>(1000 * t / T));
    }, parseQpMethod(qp));
    progress.finish();
    const CsvTable& table = run.table;
    Json j;
    j["model"] = margs.path;
    j["eye"] = eyeSideName(model.eye);
    for (auto it = run.summary.begin(); it != run.summary.end(); ++it) j[it.key()] = it.value();
    writeCsvAtomic(out, table);
    if (!plot.empty()) plotMotion(plot, table, "pursuit " + axis);
    writeOrPrint(summary, j.dump(2) + "\n");
    return 0;
  });
}

}  // namespace
STRABO_COMMAND("pursuit", "sinusoidal smooth pursuit by per-step inverse control", &runPursuit);
}  // namespace strabo::cli
