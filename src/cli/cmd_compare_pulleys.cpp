// strabo compare-pulleys: pulley hypotheses side by side on the same anatomy.
#include <iomanip>
#include <sstream>

#include "cli/command.hpp"
#include "cli/common.hpp"
#include "cli/model_args.hpp"
#include "core/json.hpp"
#include "core/log.hpp"
#include "plot/plot.hpp"
#include "results/analysis.hpp"
#include "results/results.hpp"

namespace strabo::cli {
namespace {

int runComparePulleys(int argc, char** argv) {
  CLI::App app("Pulley hypotheses side by side on one anatomy: for each (fixed: pulleys immobile; "
               "idealized: prismatic, Wei §5.4; physiological: elastic suspensions, GL/OL layers, "
               "Wei §5.5) over a gaze grid, the fixation effort Σ_strands (area fraction)·a² with "
               "Listing's torsion, the torsion the least effort chooses (--torsion free) and its "
               "spread — the thickness of Listing's plane (SD of the rotation vector's torsional "
               "component) — and the pulley positions. The table goes to standard error.",
               "strabo compare-pulleys");
  ModelArgs margs;
  std::string grid = "3x3", out, plot;
  double range = 20;
  addModelArgs(app, margs);
  app.add_option("--grid", grid, "NxM gazes (horizontal x vertical), 2 <= N, M <= 9")->default_val("3x3");
  app.add_option("--range", range, "degrees to each side")->default_val(20)->check(finiteIn(0, 40, true));
  addOutputOption(app, "--out", out, "result JSON (default: standard output)", {"json"});
  addOutputOption(app, "--plot", plot, "PNG/SVG: effort and free torsion per gaze for each hypothesis", {"png", "svg"});
  app.footer("Example:\n  strabo compare-pulleys models/normal_idealized.urdf --grid 3x3 --range 20 --out cmp.json --plot pulleys.png");
  return runApp(app, argc, argv, [&] {
    const auto [nh, nv] = parseGrid(grid, "--grid", 2, 9);
    const Model base = loadModel(margs);
    const auto gazes = gazeGrid(nh, nv, range);
    Json res;
    res["model"] = margs.path;
    res["eye"] = eyeSideName(base.eye);
    res["grid"] = grid;
    res["range_deg"] = range;
    Json hyps = Json::object();
    std::ostringstream table;
    table << std::left << std::setw(15) << "hypothesis" << std::setw(14) << "mean effort" << std::setw(14)
          << "max effort" << std::setw(22) << "Listing thickness deg" << "max |torsion| deg";
    summary(table.str());
    plot::Panel pe{"fixation effort (Listing torsion)", "gaze index", "sum a^2", {}},
        pt{"least-effort torsion (free)", "gaze index", "Listing torsion (deg)", {}};
    const std::vector<std::string> hypotheses{"fixed", "idealized", "physiological"};
    Progress progress("compare-pulleys", static_cast<long>(hypotheses.size() * gazes.size()));
    int colour = 0;
    for (const std::string& h : hypotheses) {
      const long done = static_cast<long>(colour) * static_cast<long>(gazes.size());
      const HypothesisComparison c =
          compareHypothesis(base, h, gazes, [&](int k) { progress.update(done + k); });
      plot::Series se{h, {}, {}, false, colour}, st{h, {}, {}, false, colour};
      for (std::size_t k = 0; k < c.points.size(); ++k) {
        se.x.push_back(static_cast<double>(k));
        se.y.push_back(c.points[k].effort);
        st.x.push_back(static_cast<double>(k));
        st.y.push_back(c.points[k].free_listing_torsion_deg);
      }
      hyps[h] = hypothesisJson(c);
      std::ostringstream row;
      row << std::left << std::setw(15) << h << std::setw(14) << roundTo(c.mean_effort, 5) << std::setw(14)
          << roundTo(c.max_effort, 5) << std::setw(22) << roundTo(c.free_torsion.thickness_deg, 3)
          << roundTo(c.free_torsion.max_abs_deg, 3);
      summary(row.str());
      pe.series.push_back(se);
      pt.series.push_back(st);
      ++colour;
    }
    progress.finish();
    res["hypotheses"] = hyps;
    if (!plot.empty()) plot::writePanels(plot, {pe, pt}, 1, 900, 700);
    writeOrPrint(out, res.dump(2) + "\n");
    return 0;
  });
}

}  // namespace
STRABO_COMMAND("compare-pulleys", "pulley hypotheses (fixed, idealized, physiological) side by side on one anatomy", &runComparePulleys);
}  // namespace strabo::cli
