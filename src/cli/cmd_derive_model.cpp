// strabo derive-model: write a model derived from another by Model -> Model functions (pulley
// hypothesis, pathology, surgery, sagging LR).
#include <sstream>

#include "cli/command.hpp"
#include "cli/common.hpp"
#include "cli/model_args.hpp"
#include "pulleys/pulley_hypothesis.hpp"
#include "core/error.hpp"
#include "core/log.hpp"
#include "model/urdf.hpp"

namespace strabo::cli {
namespace {

int runDeriveModel(int argc, char** argv) {
  CLI::App app("Write a model file derived from MODEL: another pulley hypothesis on its anatomy "
               "(the physiological pulley model of Wei §5.5 with its suspensions, couplings and "
               "bands), a pathology, a surgery, or a sagging LR (Wei §5.5.4). The result is a URDF "
               "every command reads.",
               "strabo derive-model");
  ModelArgs margs;
  std::string out, name, set;
  addModelArgs(app, margs);
  addClinicalArgs(app, margs);
  app.add_option("--set", set, "physiological-model options KEY=VALUE,... (with --pulleys physiological), e.g. "
                 "suspension_tension_gf=8,coupling_area_mm2=3");
  app.add_option("--name", name, "robot name of the new model (default: derived from MODEL)");
  app.add_option("--out", out, "model file to write")->required();
  app.footer("Examples:\n  strabo derive-model models/normal_idealized.urdf --pulleys physiological --out phys.urdf\n"
             "  strabo derive-model models/normal_physiological.urdf --lr-sag 0.05 --out sag.urdf");
  return runApp(app, argc, argv, [&] {
    ModelArgs base = margs;
    base.pulleys.clear();
    base.lr_sag = 0;
    Model m = loadModel(base);
    if (margs.pulleys == "physiological") {
      PhysiologicalOptions o;
      std::stringstream ss(set);
      std::string item;
      while (std::getline(ss, item, ',')) {
        const auto eq = item.find('=');
        if (eq == std::string::npos) throw Error("--set: '" + item + "' must be KEY=VALUE");
        setPhysiologicalOption(o, item.substr(0, eq), parseNumber(item.substr(eq + 1), "--set " + item.substr(0, eq)));
      }
      m = applyPulleyHypothesis(m, PulleyHypothesis::Physiological, o);
    } else {
      if (!set.empty()) throw Error("--set applies to --pulleys physiological");
      m = withPulleys(m, margs.pulleys);
    }
    if (margs.lr_sag > 0) m = clinic::applyLrSag(m, clinic::LrSag{margs.lr_sag});
    if (!name.empty()) m.name = name;
    writeModel(out, m);
    logInfo("wrote " + out);
    return 0;
  });
}

}  // namespace
STRABO_COMMAND("derive-model", "write a model derived by pulley hypothesis, pathology, surgery or LR sag", &runDeriveModel);
}  // namespace strabo::cli
