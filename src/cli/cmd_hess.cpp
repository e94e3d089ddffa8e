// strabo hess: binocular alignment over a gaze grid (both fields), the clinical read-out and
// the Hess/Lancaster chart.
#include <cmath>
#include <cstdio>
#include <iomanip>
#include <iostream>
#include <sstream>

#include "cli/command.hpp"
#include "cli/common.hpp"
#include "cli/hess_setup.hpp"
#include "cli/model_args.hpp"
#include "clinic/clinic.hpp"
#include "clinic/readout.hpp"
#include "core/error.hpp"
#include "core/json.hpp"
#include "core/log.hpp"
#include "core/units.hpp"
#include "plot/plot.hpp"
#include "results/results.hpp"

namespace strabo::cli {
namespace {

using clinic::ChartField;
using clinic::ChartPoint;

std::pair<double, double> headGaze(const Eigen::Quaterniond& q, EyeSide eye) {
  const FickAngles f = quaternionToFick(q, eye);
  return {clinic::eyeRelativeHorizontal(f.horizontal_deg, eye), f.vertical_deg};
}

EyeSide otherEye(EyeSide e) { return e == EyeSide::Right ? EyeSide::Left : EyeSide::Right; }

/// One eye's field as clinicians draw it: the target grid (squares), the inner (15°) and outer
/// (30°) fields, and where the non-fixing eye points (head-fixed right/up), joined row by row
/// and column by column; an unreachable gaze breaks its row and column.
plot::Panel fieldPanel(const ChartField& f, const std::string& title) {
  const int n = f.n;
  const EyeSide eye = otherEye(f.fixing);
  plot::Panel p{title, "head-fixed gaze, right (deg)", "up (deg)", {}};
  plot::Series targets{"target", {}, {}, true, 0};
  targets.symbol = plot::Symbol::Square;
  double lo = -f.range_deg, hi = f.range_deg;
  for (const auto& q : f.points) {
    targets.x.push_back(q.right_deg);
    targets.y.push_back(q.up_deg);
    if (q.reachable) {
      const auto g = headGaze(q.deviation.non_fixing_q, eye);
      lo = std::min({lo, g.first, g.second});
      hi = std::max({hi, g.first, g.second});
    }
  }
  for (double field : {15.0, 30.0}) {  // the inner and outer fields of the Hess screen
    plot::Series sq{field == 15.0 ? "inner 15 / outer 30 deg" : "", {}, {}, false, 6};
    for (const auto& [x, y] : {std::pair<double, double>{-1, -1}, {1, -1}, {1, 1}, {-1, 1}, {-1, -1}}) {
      sq.x.push_back(x * field);
      sq.y.push_back(y * field);
    }
    p.series.push_back(sq);
  }
  p.series.push_back(targets);
  auto gazeAt = [&](int r, int c) { return f.points[static_cast<std::size_t>(r * n + c)]; };
  for (int r = 0; r < n; ++r) {  // rows (constant up) and columns (constant right)
    for (int dir = 0; dir < 2; ++dir) {
      plot::Series line{r == 0 && dir == 0 ? std::string(eyeSideName(eye)) + " eye" : "", {}, {}, false, 1};
      for (int c = 0; c < n; ++c) {
        const ChartPoint& q = dir == 0 ? gazeAt(r, c) : gazeAt(c, r);
        if (q.reachable) {
          const auto g = headGaze(q.deviation.non_fixing_q, eye);
          line.x.push_back(g.first);
          line.y.push_back(g.second);
        } else {
          line.x.push_back(std::nan(""));  // a gap
          line.y.push_back(std::nan(""));
        }
      }
      p.series.push_back(line);
    }
  }
  // Autoscaled to everything drawn, symmetric, with a margin; ticks at the grid's own step.
  const double half = std::max(std::abs(lo), std::abs(hi)) * 1.1;
  p.xmin = p.ymin = -half;
  p.xmax = p.ymax = half;
  p.equal_axes = true;
  p.xtick = p.ytick = 2 * f.range_deg / (n - 1);
  return p;
}

Json deviationJson(const clinic::Deviation& d) {
  Json dev;
  dev["horizontal_deg"] = roundTo(d.horizontal_deg, 4);
  dev["vertical_deg"] = roundTo(d.vertical_deg, 4);
  dev["torsion_deg"] = roundTo(d.torsion_deg, 4);
  dev["horizontal_pd"] = roundTo(units::degToPrismDioptre(d.horizontal_deg), 3);
  dev["vertical_pd"] = roundTo(units::degToPrismDioptre(d.vertical_deg), 3);
  return dev;
}

Json pointsJson(const ChartField& f, EyeSide affected) {
  Json pts = Json::array();
  const EyeSide ne = otherEye(f.fixing);
  for (const auto& q : f.points) {
    Json p;
    p["gaze"] = {{"right_deg", q.right_deg}, {"up_deg", q.up_deg}};
    p["reachable"] = q.reachable;
    if (q.reachable) {
      p["deviation"] = deviationJson(q.deviation);
      p["clinical"] = clinic::describe(clinic::readingOf(q.deviation, affected));
      p["non_fixing"] = {{"eye", eyeSideName(ne)}, {"achieved", orientationJson(q.deviation.non_fixing_q, ne)}};
      if (q.deviation.fixing_torsion_free) p["fixing_torsion"] = "free (the fixing eye cannot hold Listing's torsion there)";
    } else {
      p["deviation"] = nullptr;
      p["reason"] = q.reason;
    }
    pts.push_back(p);
  }
  return pts;
}

const ChartPoint* primaryOf(const ChartField& f) {
  for (const auto& q : f.points)
    if (q.right_deg == 0 && q.up_deg == 0) return &q;
  return nullptr;
}

/// The field's clinical summary: primary position and the largest deviations.
Json summaryJson(const ChartField& f, EyeSide affected, std::string& line) {
  Json s;
  const ChartPoint* p0 = primaryOf(f);
  std::ostringstream os;
  if (p0 && p0->reachable) {
    const clinic::Reading r = clinic::readingOf(p0->deviation, affected);
    s["primary"] = clinic::describe(r);
    s["primary_horizontal_pd"] = roundTo(r.horizontal_pd, 2);
    s["primary_right_over_left_pd"] = roundTo(r.right_over_left_pd, 2);
    s["primary_torsion_deg"] = roundTo(r.torsion_deg, 2);
    os << "primary: " << clinic::describe(r);
  }
  const ChartPoint *hmax = nullptr, *vmax = nullptr;
  int unreachable = 0;
  for (const auto& q : f.points) {
    if (!q.reachable) { ++unreachable; continue; }
    if (!hmax || std::abs(q.deviation.horizontal_deg) > std::abs(hmax->deviation.horizontal_deg)) hmax = &q;
    if (!vmax || std::abs(q.deviation.vertical_deg) > std::abs(vmax->deviation.vertical_deg)) vmax = &q;
  }
  auto where = [](const ChartPoint& q) {
    std::ostringstream w;
    w << "(" << q.right_deg << ", " << q.up_deg << ")";
    return w.str();
  };
  if (hmax) {
    const clinic::Reading r = clinic::readingOf(hmax->deviation, affected);
    s["largest_horizontal"] = {{"gaze", where(*hmax)}, {"horizontal_pd", roundTo(r.horizontal_pd, 2)}};
    os << "; largest horizontal " << std::lround(std::abs(r.horizontal_pd)) << " Δ " << (r.horizontal_pd > 0 ? "ET" : "XT")
       << " at " << where(*hmax);
  }
  if (vmax) {
    const clinic::Reading r = clinic::readingOf(vmax->deviation, affected);
    s["largest_vertical"] = {{"gaze", where(*vmax)}, {"right_over_left_pd", roundTo(r.right_over_left_pd, 2)}};
    os << "; largest vertical " << std::lround(std::abs(r.right_over_left_pd)) << " Δ "
       << (r.right_over_left_pd > 0 ? "RHT" : "LHT") << " at " << where(*vmax);
  }
  s["unreachable_points"] = unreachable;
  if (unreachable) os << "; " << unreachable << " gaze(s) unreachable";
  line = os.str();
  s["text"] = line;
  return s;
}

void printTable(const ChartField& f, EyeSide affected, const std::string& summary) {
  const EyeSide ne = otherEye(f.fixing);
  std::ostringstream os;
  os << eyeSideName(f.fixing) << " eye fixing (deviation of the " << eyeSideName(ne) << " eye):\n";
  os << "  " << std::left << std::setw(16) << "gaze right,up" << "reading\n";
  for (const auto& q : f.points) {
    std::ostringstream g;
    g << std::showpos << q.right_deg << "," << q.up_deg;
    os << "  " << std::setw(16) << g.str()
       << (q.reachable ? clinic::describe(clinic::readingOf(q.deviation, affected)) : "unreachable: " + q.reason) << "\n";
  }
  os << "  " << summary << "\n";
  std::cerr << os.str();
}

int runHess(int argc, char** argv) {
  CLI::App app("Binocular alignment and the Hess/Lancaster chart. MODEL with the pathology and "
               "surgery flags is the --eye eye (the affected one); the fellow eye is --fellow "
               "MODEL2 mirrored to the other side (default: MODEL without the flags). Both fields "
               "are solved (each eye fixing in turn); a gaze that cannot be solved is reported "
               "with reachable: false and the reason. The fixing eye is held on each head-fixed "
               "target by the static inverse; the other eye follows Hering's law (--hering "
               "command: it receives the innervation its normal counterpart needs for the version "
               "the fixing eye's command encodes; literal: yoked muscles get equal innervation). "
               "The normal counterpart (Hering's reference) is --reference, else --fellow, else "
               "MODEL without the flags. " + clinic::conventionText() +
                   ". A per-gaze table and the summary go to standard error.",
               "strabo hess");
  HessArgs h;
  addHessArgs(app, h);
  std::string out, plot;
  app.add_option("--out", out, "result JSON")->required();
  app.add_option("--plot", plot, "Hess chart, SVG or PNG (both eyes' fields)");
  app.footer("Examples (right SO palsy; then a right SO tuck with a left IR recession; Bielschowsky on right tilt):\n"
             "  strabo hess models/normal_idealized.urdf --eye right --palsy SO=0 --out hess.json --plot hess.svg\n"
             "  strabo hess models/normal_idealized.urdf --eye right --palsy SO=0 \\\n"
             "      --surgery right:SO:tuck:5,left:IR:recess:3.5 --out hess_op.json --plot hess_op.svg\n"
             "  strabo hess models/normal_idealized.urdf --eye right --palsy SO=0 --head-tilt 30 --out tilt.json\n"
             "  strabo hess models/lr_sag_physiological.urdf --eye right --fellow models/normal_physiological.urdf --out sag.json");
  return runApp(app, argc, argv, [&] {
    const HessSetup hs = buildHessSetup(h);
    const int n = hs.n;
    const EyeSide fix = hs.fixing;
    clinic::DeviationOptions dopt;
    dopt.head_tilt_deg = h.head_tilt_deg;
    Progress pr("hess", 2 * n * n);
    long done = 0;
    auto tick = [&] { pr.update(++done); };
    // The fixing eye's field first (the top-level points), then the other.
    const ChartField first = clinic::hessField(hs.setup, fix, n, h.range, dopt, tick);
    const ChartField second = clinic::hessField(hs.setup, otherEye(fix), n, h.range, dopt, tick);
    pr.finish();
    const ChartField& right_fixing = fix == EyeSide::Right ? first : second;
    const ChartField& left_fixing = fix == EyeSide::Right ? second : first;
    Json j;
    j["model"] = h.margs.path;
    j["fellow_model"] = h.fellow.empty() ? h.margs.path : h.fellow;
    j["reference_model"] = hs.reference_path;
    j["affected_eye"] = eyeSideName(hs.setup.affected);
    j["fixing_eye"] = eyeSideName(fix);
    j["hering"] = h.hering;
    j["palsy"] = h.margs.palsy;
    j["stiff"] = h.margs.stiff;
    j["weak"] = h.margs.weak;
    j["surgery"] = h.margs.surgery;
    if (h.margs.lr_sag > 0) j["lr_sag"] = h.margs.lr_sag;
    if (!h.margs.pulleys.empty()) j["pulleys"] = h.margs.pulleys;
    j["grid"] = h.grid;
    j["range_deg"] = h.range;
    j["head_tilt_deg"] = h.head_tilt_deg;
    j["counter_roll_gain"] = dopt.counter_roll_gain;
    j["conventions"] = clinic::conventionText();
    j["points"] = pointsJson(first, hs.setup.affected);
    std::string rline, lline;
    Json fields;
    fields["right_fixing"]["points"] = pointsJson(right_fixing, hs.setup.affected);
    fields["right_fixing"]["summary"] = summaryJson(right_fixing, hs.setup.affected, rline);
    fields["left_fixing"]["points"] = pointsJson(left_fixing, hs.setup.affected);
    fields["left_fixing"]["summary"] = summaryJson(left_fixing, hs.setup.affected, lline);
    j["fields"] = fields;
    j["summary"] = fields[fix == EyeSide::Right ? "right_fixing" : "left_fixing"]["summary"];
    std::cerr << clinic::conventionText() << "\n";
    printTable(first, hs.setup.affected, fix == EyeSide::Right ? rline : lline);
    printTable(second, hs.setup.affected, fix == EyeSide::Right ? lline : rline);
    if (!plot.empty()) {
      std::ostringstream tl, tr;
      tl << "Left eye (right eye fixing)" << (h.head_tilt_deg != 0 ? ", head tilt " + std::to_string(std::lround(h.head_tilt_deg)) + " deg" : "");
      tr << "Right eye (left eye fixing)" << (h.head_tilt_deg != 0 ? ", head tilt " + std::to_string(std::lround(h.head_tilt_deg)) + " deg" : "");
      plot::Panel pl = fieldPanel(right_fixing, tl.str()), prt = fieldPanel(left_fixing, tr.str());
      pl.caption = rline;
      prt.caption = lline;
      plot::writePanels(plot, {pl, prt}, 2, 1300, 700);
    }
    writeJsonAtomic(out, j);
    return 0;
  });
}

}  // namespace
STRABO_COMMAND("hess", "binocular alignment over gaze: Hess/Lancaster chart, palsy, surgery, head tilt", &runHess);
}  // namespace strabo::cli
