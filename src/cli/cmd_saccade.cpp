// strabo saccade: a saccade under inverse control or the abducens drive.
#include <iostream>
#include <memory>

#include "api/api.hpp"
#include "cli/command.hpp"
#include "cli/common.hpp"
#include "cli/model_args.hpp"
#include "cli/motion_plot.hpp"
#include "control/saccade.hpp"
#include "core/error.hpp"
#include "core/json.hpp"
#include "core/log.hpp"
#include "results/results.hpp"

namespace strabo::cli {
namespace {

int runSaccadeCmd(int argc, char** argv) {
  CLI::App app("A saccade between two gazes (Listing's law at both ends), with the desired time "
               "course from the human main sequence. --drive solver: per-step inverse control "
               "(Ipopt QP of Wei Eq 5.1 every 1 ms); --drive abducens: every muscle follows the "
               "abducens firing-rate model FR = b + kE + rĖ (k 4.2, r 5.0; Sylvestre & Cullen 1999 "
               "as fitted in Wei §5.4.1), scaled between the solved start and end innervations, and "
               "the forward simulation shows the saccade it produces.",
               "strabo saccade");
  ModelArgs margs;
  std::string from = "0,0", to, drive = "solver", out, plot, summary;
  SaccadeOptions opt;
  addModelArgs(app, margs);
  addClinicalArgs(app, margs);
  app.add_option("--from", from, "start gaze H,V (eye-relative Fick deg)")->default_val("0,0");
  app.add_option("--to", to, "end gaze H,V")->required();
  app.add_option("--drive", drive, "solver | abducens")->default_val("solver");
  std::string qp = "ipopt";
  app.add_option("--qp", qp, "per-step QP solver: ipopt (interior point) | active-set (exact, Eigen)")
      ->default_val("ipopt");
  app.add_option("--onset", opt.onset_s, "fixation before the saccade (s)")->default_val(0.02);
  app.add_option("--settle", opt.settle_s, "simulated after the movement (s)")->default_val(0.25);
  app.add_option("--out", out, "time series CSV")->required();
  app.add_option("--plot", plot, "PNG or SVG figure (position, speed, innervation)");
  app.add_option("--summary", summary, "JSON with the main-sequence metrics (default: stdout)");
  std::string command = "self";
  app.add_option("--command", command,
                 "self: the solver controls this (possibly paretic) eye; normal: the eye receives the "
                 "innervation a normal eye uses for the saccade (healthy fellow fixating, Hering)")
      ->default_val("self");
  app.footer("Example:\n  strabo saccade models/normal_idealized.urdf --from 0,0 --to 20,0 --out sac.csv --plot sac.png\n"
             "  strabo saccade models/normal_idealized.urdf --palsy SO=0 --command normal --from -10,0 --to -10,-20 --out sop.csv\n"
             "  strabo saccade models/normal_idealized.urdf --to 20,0 --qp active-set --out sac.csv\n"
             "Columns: t_s,horizontal_deg,vertical_deg,torsion_deg,qw,qx,qy,qz,a_<strand>...,\n"
             "horizontal_dps,vertical_dps,torsion_dps,target_{horizontal,vertical,torsion}_deg.\n"
             "a_<strand> at t is the innervation applied from t to the next sample.");
  return runApp(app, argc, argv, [&] {
    const Model model = loadModel(margs);
    opt.control.qp.method = parseQpMethod(qp);
    if (drive == "solver") opt.drive = SaccadeDrive::Solver;
    else if (drive == "abducens") opt.drive = SaccadeDrive::Abducens;
    else throw Error("--drive must be solver or abducens, got '" + drive + "'");
    const auto f = parsePair(from, "--from"), t = parsePair(to, "--to");
    const Plant plant(model);
    std::unique_ptr<Plant> normal;
    if (command == "normal") {
      ModelArgs plain = margs;
      plain.palsy = plain.stiff = plain.weak = plain.surgery = "";
      normal = std::make_unique<Plant>(loadModel(plain));
      opt.normal_reference = normal.get();
      if (opt.drive != SaccadeDrive::Solver) throw Error("--command normal needs --drive solver");
    } else if (command != "self") {
      throw Error("--command must be self or normal");
    }
    const SaccadeRun run = runSaccade(plant, f[0], f[1], t[0], t[1], opt);
    if (run.controller.failures > 0)
      logWarning(std::to_string(run.controller.failures) + " of " + std::to_string(run.controller.solves) +
                 " per-step QPs did not converge (previous innervation kept)");
    const CsvTable table = motionTable(model, run.samples, &run.desired);
    Json j;
    j["model"] = margs.path;
    j["eye"] = eyeSideName(model.eye);
    j["drive"] = drive;
    if (drive == "solver") j["qp_solver"] = qpMethodName(opt.control.qp.method);
    const Json body = api::saccadeSummaryJson(model, run);
    for (auto it = body.begin(); it != body.end(); ++it) j[it.key()] = it.value();
    writeCsvAtomic(out, table);
    if (!plot.empty()) plotMotion(plot, table, "saccade " + from + " -> " + to + " (" + drive + ")");
    writeOrPrint(summary, j.dump(2) + "\n");
    return 0;
  });
}

}  // namespace
STRABO_COMMAND("saccade", "a saccade by inverse control or the abducens drive", &runSaccadeCmd);
}  // namespace strabo::cli
