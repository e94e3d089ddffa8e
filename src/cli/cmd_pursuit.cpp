// strabo pursuit: sinusoidal smooth pursuit under per-step inverse control.
#include <iostream>

#include "cli/command.hpp"
#include "cli/common.hpp"
#include "cli/model_args.hpp"
#include "cli/motion_plot.hpp"
#include "control/dynamic.hpp"
#include "control/fixation.hpp"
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
    if (axis != "horizontal" && axis != "vertical") throw Error("--axis must be horizontal or vertical");
    if (!(period > 0) || !(cycles > 0)) throw Error("--period and --cycles must be positive");
    const Plant plant(model);
    const PursuitTrajectory traj(amplitude, period, axis == "horizontal", model.eye);
    const FixationResult start = solveFixation(plant.mechanics(), FixationTarget{});
    PlantState s0;
    s0.pose = start.achieved.pose;
    s0.rates.w_HG_H = traj.at(0).w;  // already moving with the target
    s0.rates.pulley_v_mm_s.assign(s0.pose.pulley_s_mm.size(), 0.0);
    DynamicOptions opt;
    opt.qp.method = parseQpMethod(qp);
    InnervationController ctl(plant.mechanics(), traj, opt);
    SimulationOptions so;
    Progress progress("pursuit", 1000);
    so.progress = [&](double t, double T) { progress.update(static_cast<long>(1000 * t / T)); };
    const double T = cycles * period;
    const auto r = plant.simulateControlled([&](const PlantState& st, std::vector<double>& a) { ctl(st, a); },
                                            s0, T, opt.control_interval_s, so);
    progress.finish();
    std::vector<Eigen::Quaterniond> desired;
    double worst = 0;
    for (const auto& smp : r.samples) {
      desired.push_back(traj.orientation(smp.t_s));
      worst = std::max(worst, angleBetweenDeg(smp.q_HG, desired.back()));
    }
    CsvTable table = motionTable(model, r.samples, &desired);
    appendThirdsStretch(plant.mechanics(), r.samples, {"LR", "MR"}, table);
    Json j;
    j["model"] = margs.path;
    j["eye"] = eyeSideName(model.eye);
    j["amplitude_deg"] = amplitude;
    j["period_s"] = period;
    j["axis"] = axis;
    j["max_tracking_error_deg"] = roundTo(worst, 5);
    j["qp"] = {{"solves", ctl.stats().solves}, {"failures", ctl.stats().failures}};
    // Stretch ratios of the thirds (Wei Fig 5.9; compare Piccirelli et al. 2007).
    Json thirds = Json::object();
    for (const std::string m : {"LR", "MR"}) {
      Json mj = Json::object();
      for (const std::string part : {"posterior", "middle", "anterior"}) {
        const std::size_t c = table.column(m + "_" + part + "_stretch");
        double lo = 1e9, hi = -1e9;
        for (const auto& row : table.rows) { lo = std::min(lo, row[c]); hi = std::max(hi, row[c]); }
        mj[part] = {{"min", roundTo(lo, 5)}, {"max", roundTo(hi, 5)}};
      }
      mj["segmented"] = model.muscle(m).segment_area.size() == 3;
      thirds[m] = mj;
    }
    j["stretch_ratios"] = thirds;
    writeCsvAtomic(out, table);
    if (!plot.empty()) plotMotion(plot, table, "pursuit " + axis);
    writeOrPrint(summary, j.dump(2) + "\n");
    return 0;
  });
}

}  // namespace
STRABO_COMMAND("pursuit", "sinusoidal smooth pursuit by per-step inverse control", &runPursuit);
}  // namespace strabo::cli
