// strabo hess: binocular alignment over a gaze grid, and the Hess/Lancaster chart.
#include <cmath>

#include "api/api.hpp"
#include "cli/command.hpp"
#include "cli/common.hpp"
#include "cli/model_args.hpp"
#include "clinic/clinic.hpp"
#include "core/error.hpp"
#include "core/json.hpp"
#include "core/log.hpp"
#include "core/units.hpp"
#include "model/urdf.hpp"
#include "plot/plot.hpp"
#include "results/results.hpp"

namespace strabo::cli {
namespace {

using clinic::Deviation;

std::pair<double, double> headGaze(const Eigen::Quaterniond& q, EyeSide eye) {
  const FickAngles f = quaternionToFick(q, eye);
  return {clinic::eyeRelativeHorizontal(f.horizontal_deg, eye), f.vertical_deg};
}

/// One eye's field as clinicians draw it: the target grid and where the eye points (head-fixed
/// right/up), joined row by row and column by column.
plot::Panel fieldPanel(const std::vector<Deviation>& devs, int n, EyeSide eye, double range, const std::string& title) {
  plot::Panel p{title, "right (deg)", "up (deg)", {}};
  plot::Series targets{"target", {}, {}, true, 0};
  std::vector<std::pair<double, double>> at;
  for (const auto& d : devs) {
    targets.x.push_back(d.right_deg);
    targets.y.push_back(d.up_deg);
    at.push_back(headGaze(d.non_fixing_q, eye));
  }
  p.series.push_back(targets);
  for (int r = 0; r < n; ++r) {  // rows (constant up) and columns (constant right)
    plot::Series row{r == 0 ? std::string(eyeSideName(eye)) + " eye" : "", {}, {}, false, 1},
        col{"", {}, {}, false, 1};
    for (int c = 0; c < n; ++c) {
      row.x.push_back(at[static_cast<std::size_t>(r * n + c)].first);
      row.y.push_back(at[static_cast<std::size_t>(r * n + c)].second);
      col.x.push_back(at[static_cast<std::size_t>(c * n + r)].first);
      col.y.push_back(at[static_cast<std::size_t>(c * n + r)].second);
    }
    p.series.push_back(row);
    p.series.push_back(col);
  }
  p.xmin = p.ymin = -1.6 * range;
  p.xmax = p.ymax = 1.6 * range;
  return p;
}

int runHess(int argc, char** argv) {
  CLI::App app("Binocular alignment and the Hess/Lancaster chart. MODEL with the pathology and "
               "surgery flags is the --eye eye (the affected one); the fellow eye is --fellow "
               "MODEL2 mirrored to the other side (default: MODEL without the flags). The fixing "
               "eye is held on each head-fixed target by the static inverse; the other eye follows "
               "Hering's law (--hering command: it receives the innervation its normal counterpart "
               "needs for the version the fixing eye's command encodes; literal: yoked muscles get "
               "equal innervation). Deviation of the non-fixing eye: horizontal + = eso, vertical "
               "+ = the affected eye higher, torsion + = excyclo; also in prism dioptres.",
               "strabo hess");
  ModelArgs margs;
  std::string fellow, fixing = "healthy", grid = "3x3", out, plot, hering = "command";
  double range = 20;
  addModelArgs(app, margs);
  addClinicalArgs(app, margs);
  app.add_option("--fellow", fellow, "model of the fellow eye (mirrored to the other side)");
  app.add_option("--fixing", fixing, "right | left | healthy | affected")->default_val("healthy");
  app.add_option("--grid", grid, "3x3 | 5x5")->default_val("3x3");
  app.add_option("--range", range, "degrees to each side of primary")->default_val(20);
  app.add_option("--hering", hering, "command | literal")->default_val("command");
  app.add_option("--out", out, "result JSON")->required();
  app.add_option("--plot", plot, "Hess chart, SVG or PNG (both eyes' fields)");
  app.footer("Example (right SO palsy, then a right SO tuck with a left IR recession):\n"
             "  strabo hess models/normal_idealized.urdf --eye right --palsy SO=0 --out hess.json --plot hess.svg\n"
             "  strabo hess models/normal_idealized.urdf --eye right --palsy SO=0 \\\n"
             "      --surgery right:SO:tuck:5,left:IR:recess:3.5 --out hess_op.json --plot hess_op.svg");
  return runApp(app, argc, argv, [&] {
    setLogLevel(parseLogLevel(margs.log_level));
    ReadOptions ro;
    ro.strict = margs.strict;
    const EyeSide affected = parseEyeSide(margs.eye);
    int n = 0;
    if (grid == "3x3") n = 3;
    else if (grid == "5x5") n = 5;
    else throw Error("--grid must be 3x3 or 5x5, got '" + grid + "'");
    if (!(range > 0 && range <= 40)) throw Error("--range must be in (0, 40] degrees");
    api::HessOptions ho;
    ho.affected = affected;
    ho.fixing = fixing;
    ho.n = n;
    ho.range_deg = range;
    ho.hering = hering;
    ho.pulleys = margs.pulleys;
    const Model base = readModel(margs.path, ro);
    const Model fellow_base = fellow.empty() ? base : readModel(fellow, ro);
    Progress pr("hess", plot.empty() ? n * n : 2 * n * n);
    const api::HessRun run = api::runHess(
        base, fellow_base, ho, [&](const Model& m, EyeSide aff) { return applyClinical(m, margs, aff); },
        [&](long done) { pr.update(done); });
    const EyeSide fix = run.fixing;
    const auto& devs = run.points;
    Json j;
    j["model"] = margs.path;
    j["fellow_model"] = fellow.empty() ? margs.path : fellow;
    j["affected_eye"] = run.json["affected_eye"];
    j["fixing_eye"] = run.json["fixing_eye"];
    j["hering"] = hering;
    j["palsy"] = margs.palsy;
    j["stiff"] = margs.stiff;
    j["weak"] = margs.weak;
    j["surgery"] = margs.surgery;
    j["grid"] = grid;
    j["range_deg"] = range;
    j["points"] = run.json["points"];
    if (!plot.empty()) {
      auto field = [&](EyeSide fixing_eye) {
        return api::hessField(run.setup, fixing_eye, ho, [&](long done) { pr.update(n * n + done); });
      };
      const auto rf = fix == EyeSide::Left ? devs : field(EyeSide::Left);   // right eye's field
      const auto lf = fix == EyeSide::Right ? devs : field(EyeSide::Right);  // left eye's field
      plot::writePanels(plot, {fieldPanel(lf, n, EyeSide::Left, range, "Left eye (right eye fixing)"),
                               fieldPanel(rf, n, EyeSide::Right, range, "Right eye (left eye fixing)")},
                        2, 1200, 600);
    }
    pr.finish();
    writeJsonAtomic(out, j);
    return 0;
  });
}

}  // namespace
STRABO_COMMAND("hess", "binocular alignment over gaze: Hess/Lancaster chart, palsy, surgery", &runHess);
}  // namespace strabo::cli
