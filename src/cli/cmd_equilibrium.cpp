// strabo equilibrium: the forward static problem.
#include "api/api.hpp"
#include "cli/command.hpp"
#include "cli/common.hpp"
#include "cli/model_args.hpp"
#include "core/json.hpp"

namespace strabo::cli {
namespace {

int runEquilibrium(int argc, char** argv) {
  CLI::App app("Forward static problem: the eye position (and pulley positions) where all forces "
               "balance for the given innervations. Unnamed muscles stay at their tonic value.",
               "strabo equilibrium");
  ModelArgs margs;
  std::string innervation, out;
  addModelArgs(app, margs);
  app.add_option("--innervation", innervation,
                 "NAME=x sets, NAME=+x / NAME=-x offsets from tonic; NAME is a muscle (LR) or a "
                 "strand (LR_GL)");
  app.add_option("--out", out, "result JSON")->required();
  app.footer("Example:\n  strabo equilibrium models/normal_idealized.urdf --innervation LR=+0.1,MR=-0.05 --out eq.json\n"
             "Output: achieved.{horizontal,vertical,torsion}_deg, quaternion, innervation,\n"
             "muscles.<M>.{force_gf,length_mm,...}, pulleys.<M>.position_mm, solver.");
  return runApp(app, argc, argv, [&] {
    const Model model = loadModel(margs);
    const OrbitMechanics mech(model);
    const auto a = parseInnervation(model, innervation, model.tonicInnervation());
    Json j;
    j["model"] = margs.path;
    j["eye"] = eyeSideName(model.eye);
    const Json body = api::equilibriumJson(mech, a);
    for (auto it = body.begin(); it != body.end(); ++it) j[it.key()] = it.value();
    writeJsonAtomic(out, j);
    return 0;
  });
}

}  // namespace
STRABO_COMMAND("equilibrium", "forward statics: where the eye rests for given innervations", &runEquilibrium);
}  // namespace strabo::cli
