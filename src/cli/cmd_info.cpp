// strabo info: what a model contains, in primary position.
#include <iostream>

#include "api/api.hpp"
#include "cli/command.hpp"
#include "cli/common.hpp"
#include "cli/model_args.hpp"
#include "core/json.hpp"

namespace strabo::cli {
namespace {

int runInfo(int argc, char** argv) {
  CLI::App app("Describe a model: muscles, strands, primary-position lengths, moment arms, "
               "tonic innervations, pulleys and the globe.",
               "strabo info");
  ModelArgs margs;
  std::string out;
  addModelArgs(app, margs);
  app.add_option("--out", out, "write the JSON here instead of standard output");
  app.footer("Example:\n  strabo info models/normal_idealized.urdf --eye left --out info.json");
  return runApp(app, argc, argv, [&] {
    const Model model = loadModel(margs);
    const Json j = api::infoJson(model, margs.path);
    writeOrPrint(out, j.dump(2) + "\n");
    return 0;
  });
}

}  // namespace
STRABO_COMMAND("info", "describe a model (muscles, lengths, moment arms, tonic innervation)", &runInfo);
}  // namespace strabo::cli
