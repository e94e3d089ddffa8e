// strabo compare-pulleys: pulley hypotheses side by side on the same anatomy.
#include <cmath>
#include <iomanip>
#include <iostream>
#include <sstream>

#include "cli/command.hpp"
#include "cli/common.hpp"
#include "cli/model_args.hpp"
#include "control/fixation.hpp"
#include "pulleys/pulley_hypothesis.hpp"
#include "core/error.hpp"
#include "core/io.hpp"
#include "core/json.hpp"
#include "plot/plot.hpp"
#include "results/results.hpp"

namespace strabo::cli {
namespace {

int runComparePulleys(int argc, char** argv) {
  CLI::App app("Pulley hypotheses side by side on one anatomy: for each (fixed: pulleys immobile; "
               "idealized: prismatic, Wei §5.4; physiological: elastic suspensions, GL/OL layers, "
               "Wei §5.5) over a gaze grid, the fixation effort Σ_strands (area fraction)·a² with "
               "Listing's torsion, the torsion the least effort chooses (--torsion free) and its "
               "spread — the thickness of Listing's plane (SD of the rotation vector's torsional "
               "component) — and the pulley positions.",
               "strabo compare-pulleys");
  ModelArgs margs;
  std::string grid = "3x3", out, plot;
  double range = 20;
  addModelArgs(app, margs);
  app.add_option("--grid", grid, "NxN gazes")->default_val("3x3");
  app.add_option("--range", range, "degrees to each side")->default_val(20);
  app.add_option("--out", out, "result JSON (default: standard output)");
  app.add_option("--plot", plot, "PNG/SVG: effort and free torsion per gaze for each hypothesis");
  app.footer("Example:\n  strabo compare-pulleys models/normal_idealized.urdf --grid 3x3 --range 20 --plot pulleys.png");
  return runApp(app, argc, argv, [&] {
    const int n = grid == "3x3" ? 3 : grid == "5x5" ? 5 : 0;
    if (!n) throw Error("--grid must be 3x3 or 5x5");
    if (!(range > 0 && range <= 40)) throw Error("--range must be in (0, 40] degrees");
    const Model base = loadModel(margs);
    Json res;
    res["model"] = margs.path;
    res["eye"] = eyeSideName(base.eye);
    res["grid"] = grid;
    res["range_deg"] = range;
    Json hyps = Json::object();
    std::ostringstream table;
    table << std::left << std::setw(15) << "hypothesis" << std::setw(14) << "mean effort" << std::setw(14)
          << "max effort" << std::setw(22) << "Listing thickness deg" << "max |torsion| deg\n";
    std::vector<plot::Panel> panels;
    plot::Panel pe{"fixation effort (Listing torsion)", "gaze index", "sum a^2", {}},
        pt{"least-effort torsion (free)", "gaze index", "Listing torsion (deg)", {}};
    int colour = 0;
    for (const std::string h : {"fixed", "idealized", "physiological"}) {
      const Model m = applyPulleyHypothesis(base, parsePulleyHypothesis(h));
      const OrbitMechanics mech(m);
      Json pts = Json::array();
      double sum = 0, mx = 0, tsum = 0, tsq = 0, tmax = 0;
      plot::Series se{h, {}, {}, false, colour}, st{h, {}, {}, false, colour};
      int k = 0;
      for (int j = 0; j < n; ++j)
        for (int i = 0; i < n; ++i, ++k) {
          FixationTarget t;
          t.horizontal_deg = -range + 2 * range * i / (n - 1);
          t.vertical_deg = -range + 2 * range * j / (n - 1);
          const FixationResult r = solveFixation(mech, t);
          const double e = fixationEffort(m, r.strand_innervation);
          t.torsion = TorsionMode::Free;
          const FixationResult f = solveFixation(mech, t);
          const double lt = listingTorsionDeg(f.achieved.pose.q_HG, m.eye);
          sum += e;
          mx = std::max(mx, e);
          tsum += lt;
          tsq += lt * lt;
          tmax = std::max(tmax, std::abs(lt));
          se.x.push_back(k);
          se.y.push_back(e);
          st.x.push_back(k);
          st.y.push_back(lt);
          Json p;
          p["gaze"] = {{"horizontal_deg", t.horizontal_deg}, {"vertical_deg", t.vertical_deg}};
          p["effort"] = roundTo(e, 6);
          p["free_listing_torsion_deg"] = roundTo(lt, 4);
          p["pulleys"] = pulleysJson(mech, r.achieved.pose, nullptr);
          pts.push_back(p);
        }
      const double N = n * n, mean_t = tsum / N;
      const double sd = std::sqrt(std::max(0.0, tsq / N - mean_t * mean_t));
      Json hj;
      hj["mean_effort"] = roundTo(sum / N, 6);
      hj["max_effort"] = roundTo(mx, 6);
      hj["listing_plane_thickness_deg"] = roundTo(sd, 4);
      hj["max_abs_free_torsion_deg"] = roundTo(tmax, 4);
      hj["fixations"] = pts;
      hyps[h] = hj;
      table << std::setw(15) << h << std::setw(14) << roundTo(sum / N, 5) << std::setw(14) << roundTo(mx, 5)
            << std::setw(22) << roundTo(sd, 3) << roundTo(tmax, 3) << "\n";
      pe.series.push_back(se);
      pt.series.push_back(st);
      ++colour;
    }
    res["hypotheses"] = hyps;
    std::cerr << table.str();
    if (!plot.empty()) plot::writePanels(plot, {pe, pt}, 1, 900, 700);
    writeOrPrint(out, res.dump(2) + "\n");
    return 0;
  });
}

}  // namespace
STRABO_COMMAND("compare-pulleys", "pulley hypotheses (fixed, idealized, physiological) side by side on one anatomy", &runComparePulleys);
}  // namespace strabo::cli
