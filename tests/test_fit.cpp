// Patient fitting: measured-chart input (every bad file rejected with a message naming the
// problem), the dispatcher (same results for any number of workers), and recovery of hidden
// pathology parameters from charts that the hess API generates and a clinician would round
// to 1 Δ. strabo fit's exit codes as a user meets them.
#include <cmath>
#include <filesystem>
#include <fstream>
#include <string>

#include "api/api.hpp"
#include "clinic/clinic.hpp"
#include "core/error.hpp"
#include "core/units.hpp"
#include "fit/fit.hpp"
#include "model/urdf.hpp"
#include "cli_run.hpp"
#include "strabo_test.hpp"

namespace fs = std::filesystem;
using strabo::test::cliPath;
using strabo::test::sourcePath;

namespace strabo::fit {
namespace {

const std::string kIdeal = sourcePath("models/normal_idealized.urdf");

fs::path tmp(const std::string& name) {
  return fs::temp_directory_path() / ("strabo_fit_" + std::to_string(::getpid()) + "_" + name);
}
std::string writeFile(const std::string& name, const std::string& text) {
  const fs::path p = tmp(name);
  std::ofstream(p) << text;
  return p.string();
}
/// The message of the Error `f` throws ("" if none).
template <class F>
std::string errorOf(F f) {
  try {
    f();
  } catch (const Error& e) {
    return e.what();
  }
  return "";
}
bool has(const std::string& s, const std::string& part) { return s.find(part) != std::string::npos; }

TEST(MeasuredChart, ReadsCsvWithUnmeasuredCellsAndWeights) {
  const std::string f = writeFile("ok.csv",
                                  "gaze_right_deg,gaze_up_deg,horizontal_pd,vertical_pd,weight\n"
                                  "0,0,1,4,2\n"
                                  "-20,0,,6,\n"
                                  "20,-20,3,-1,1\n");
  const MeasuredChart c = readMeasuredChart(f);
  ASSERT_EQ(c.points.size(), 3u);
  EXPECT_EQ(c.fixing, "");
  EXPECT_EQ(c.points[0].vertical_pd, 4);
  EXPECT_EQ(c.points[0].weight, 2);
  EXPECT_TRUE(std::isnan(c.points[1].horizontal_pd));
  EXPECT_EQ(c.points[1].weight, 1);
  EXPECT_TRUE(std::isnan(c.points[2].torsion_deg));  // column absent: not measured
  fs::remove(f);
}

TEST(MeasuredChart, RejectsBadFilesNamingTheProblem) {
  struct Case {
    const char* text;
    const char* message;
  };
  const Case cases[] = {
      {"gaze_right_deg,horizontal_pd\n0,1\n", "missing column 'gaze_up_deg'"},
      {"gaze_right_deg,gaze_up_deg\n0,0\n", "no measured column"},
      {"gaze_right_deg,gaze_up_deg,vertical_pd\n0,0,nan\n", "leave the cell empty"},
      {"gaze_right_deg,gaze_up_deg,vertical_pd\n0,0,abc\n", "is not a number"},
      {"gaze_right_deg,gaze_up_deg,vertical_pd\n0,0,1\n0,0,2\n", "appears twice"},
      {"gaze_right_deg,gaze_up_deg,vertical_pd\n45,0,1\n", "outside the model's range"},
      {"gaze_right_deg,gaze_up_deg,vertical_pd,weight\n0,0,1,-1\n", "weight must be a positive"},
      {"gaze_right_deg,gaze_up_deg,vertical_pd,colour\n0,0,1,2\n", "unknown column 'colour'"},
      {"gaze_right_deg,gaze_up_deg,vertical_pd\n0,0\n", "2 cells, the header has 3"},
      {"gaze_right_deg,gaze_up_deg,vertical_pd,horizontal_pd\n0,0,,\n", "nothing measured"},
      {"gaze_right_deg,gaze_up_deg,vertical_pd\n", "no gazes"},
  };
  for (const Case& c : cases) {
    const std::string f = writeFile("bad.csv", c.text);
    const std::string e = errorOf([&] { readMeasuredChart(f); });
    EXPECT_TRUE(has(e, c.message)) << c.text << "\n-> '" << e << "'";
    EXPECT_TRUE(has(e, f)) << "the message names the file: " << e;
    fs::remove(f);
  }
}

TEST(MeasuredChart, ReadsHessJsonSkippingUnreachableGazes) {
  const std::string f = writeFile("h.json", R"({"fixing_eye": "left", "points": [
    {"gaze": {"right_deg": 0, "up_deg": 0}, "reachable": true,
     "deviation": {"horizontal_pd": 0.5, "vertical_pd": 3.2, "torsion_deg": 1.7}},
    {"gaze": {"right_deg": 20, "up_deg": 20}, "reachable": false, "deviation": null}]})");
  const MeasuredChart c = readMeasuredChart(f);
  EXPECT_EQ(c.fixing, "left");
  ASSERT_EQ(c.points.size(), 1u);
  EXPECT_EQ(c.points[0].vertical_pd, 3.2);
  EXPECT_EQ(c.points[0].torsion_deg, 1.7);
  fs::remove(f);
  const std::string g = writeFile("bad.json", R"({"fixing_eye": "left"})");
  EXPECT_TRUE(has(errorOf([&] { readMeasuredChart(g); }), "no \"points\" array"));
  fs::remove(g);
}

TEST(FreeParameters, ParsesKindsAndBoundsAndRejectsBadItems) {
  const auto f = parseFree("SO,io:stiff,CN6:weak");
  ASSERT_EQ(f.size(), 3u);
  EXPECT_EQ(f[0].name(), "SO");
  EXPECT_EQ(f[0].lo, 0);
  EXPECT_EQ(f[0].hi, 1);
  EXPECT_EQ(f[1].name(), "IO:stiff");
  EXPECT_EQ(f[2].kind, Kind::Weak);
  EXPECT_TRUE(has(errorOf([] { parseFree("XY"); }), "not a muscle"));
  EXPECT_TRUE(has(errorOf([] { parseFree("SO:broken"); }), "palsy, stiff or weak"));
  EXPECT_TRUE(has(errorOf([] { parseFree("SO,SO"); }), "appears twice"));
}

TEST(Dispatcher, SameResultsInIndexOrderForAnyNumberOfWorkers) {
  // Oracle: the serial map. Each task's result depends only on its index.
  auto task = [](std::size_t i) { return std::vector<double>{static_cast<double>(i), std::sin(0.1 * i), 1.0 / (1 + i)}; };
  const auto serial = makeLocalDispatcher(1)->map(7, task);
  for (int jobs : {2, 3, 8}) EXPECT_EQ(makeLocalDispatcher(jobs)->map(7, task), serial) << jobs << " workers";
  auto failing = [](std::size_t i) -> std::vector<double> {
    if (i == 4) throw Error("task four failed");
    return {1.0};
  };
  EXPECT_EQ(errorOf([&] { makeLocalDispatcher(3)->map(6, failing); }), "task four failed");
}

/// The hess API's chart of the right eye with `apply`, left eye fixing, 3×3 over ±20°,
/// rounded to whole prism dioptres (horizontal and vertical; no torsion, as on a Hess screen).
MeasuredChart roundedChart(const Model& base, const std::function<Model(const Model&)>& apply) {
  api::HessOptions o;
  o.affected = EyeSide::Right;
  o.fixing = "left";
  o.n = 3;
  o.range_deg = 20;
  const api::HessRun run = api::runHess(base, base, o, [&](const Model& m, EyeSide aff) {
    return m.eye == aff ? apply(m) : m;
  });
  MeasuredChart c;
  c.source = "hess API";
  c.fixing = "left";
  for (const auto& q : run.fixing_field.points) {
    EXPECT_TRUE(q.reachable) << q.reason;
    MeasuredPoint p;
    p.right_deg = q.right_deg;
    p.up_deg = q.up_deg;
    p.horizontal_pd = std::round(units::degToPrismDioptre(q.deviation.horizontal_deg));
    p.vertical_pd = std::round(units::degToPrismDioptre(q.deviation.vertical_deg));
    c.points.push_back(p);
  }
  return c;
}

/// Bound on the error of a one-parameter least-squares estimate when every reading carries a
/// rounding error of at most 0.5 Δ (linearised: δx = Σ J_i e_i / Σ J_i², |e_i| ≤ 0.5), times
/// 1.5 for the curvature over that step, plus the optimiser's tolerance 0.005.
double roundingBound(const FitResult& r) {
  double s1 = 0, s2 = 0;
  for (const auto& row : r.jacobian) {
    s1 += std::abs(row[0]);
    s2 += row[0] * row[0];
  }
  return 1.5 * 0.5 * s1 / s2 + 0.005;
}

FitProblem problemFor(const Model& base, const MeasuredChart& chart, const std::string& free) {
  FitProblem p;
  p.base = base;
  p.fellow_base = base;
  p.options.affected = EyeSide::Right;
  p.options.fixing = "left";
  p.chart = chart;
  p.free = parseFree(free);
  return p;
}

TEST(FitChart, RecoversPartialSuperiorObliquePalsyFromRoundedChart) {
  const Model base = readModel(kIdeal);
  const double truth = 0.3;
  const MeasuredChart chart = roundedChart(base, [&](const Model& m) { return clinic::applyPalsy(m, clinic::Palsy{"SO", truth}); });
  const FitProblem p = problemFor(base, chart, "SO");
  FitOptions o;
  o.starts = 2;
  auto d = makeLocalDispatcher(2);
  const FitResult r = fitChart(p, o, *d);
  const double bound = roundingBound(r);
  std::cerr << "SO: fitted " << r.value[0] << " ± " << r.uncertainty[0] << ", truth " << truth << ", bound " << bound
            << ", residual " << r.residual_pd_rms << " Δ rms, " << r.evaluations << " evaluations\n";
  EXPECT_TRUE(strabo::test::near(r.value[0], truth, bound));
  // Rounding to 1 Δ leaves at most 0.5 Δ per reading; the fit cannot do worse than the truth.
  EXPECT_LE(r.residual_pd_rms, 0.5);
  EXPECT_TRUE(std::isfinite(r.uncertainty[0]) && r.uncertainty[0] > 0);
}

TEST(FitChart, RecoversPartialAbducensPalsyFromRoundedChart) {
  const Model base = readModel(kIdeal);
  const double truth = 0.4;
  const MeasuredChart chart = roundedChart(base, [&](const Model& m) { return clinic::applyPalsy(m, clinic::Palsy{"CN6", truth}); });
  const FitProblem p = problemFor(base, chart, "CN6");
  FitOptions o;
  o.starts = 2;
  auto d = makeLocalDispatcher(2);
  const FitResult r = fitChart(p, o, *d);
  const double bound = roundingBound(r);
  std::cerr << "CN6: fitted " << r.value[0] << " ± " << r.uncertainty[0] << ", truth " << truth << ", bound " << bound
            << ", residual " << r.residual_pd_rms << " Δ rms, " << r.evaluations << " evaluations\n";
  EXPECT_TRUE(strabo::test::near(r.value[0], truth, bound));
  EXPECT_LE(r.residual_pd_rms, 0.5);
}

TEST(FitChart, IdenticalResultsForOneAndTwoWorkers) {
  // Two parameters, two starts, two iterations: enough to exercise both dispatch paths
  // (starts over workers, columns over workers); the oracle is the serial run, bit for bit.
  const Model base = readModel(kIdeal);
  const MeasuredChart chart = roundedChart(base, [](const Model& m) { return clinic::applyPalsy(m, clinic::Palsy{"SO", 0.5}); });
  const FitProblem p = problemFor(base, chart, "SO,IO");
  FitOptions o;
  o.starts = 2;
  o.max_iterations = 2;
  auto d1 = makeLocalDispatcher(1);
  auto d2 = makeLocalDispatcher(2);
  const FitResult a = fitChart(p, o, *d1), b = fitChart(p, o, *d2);
  EXPECT_EQ(a.value, b.value);
  EXPECT_EQ(a.residuals, b.residuals);
  EXPECT_EQ(a.evaluations, b.evaluations);
  o.starts = 1;  // one start: the finite-difference columns are the dispatched work
  EXPECT_EQ(fitChart(p, o, *d1).value, fitChart(p, o, *d2).value);
}

TEST(Plan, SuperiorObliqueTuckBringsPrimaryVerticalWithinOneAndAHalfPrismDioptres) {
  // A complete right SO palsy (about 5 Δ RHT in primary in this model). The classic
  // operation, an SO tuck, is searched over 0–10 mm; the target: the predicted primary
  // vertical deviation within 1.5 Δ (a clinically successful outcome, within the 1–2 Δ a
  // patient fuses). The oracle for "the plan helped" is the unoperated deviation.
  const Model base = readModel(kIdeal);
  FitProblem p;
  p.base = base;
  p.fellow_base = base;
  p.options.affected = EyeSide::Right;
  p.options.fixing = "left";
  p.known = [](const Model& m, EyeSide aff) { return m.eye == aff ? clinic::applyPalsy(m, clinic::Palsy{"SO", 0}) : m; };
  p.chart = planObjective(3, 20, false);
  p.free = parseOperations("right:SO:tuck:0-10");
  EXPECT_EQ(p.free[0].name(), "right:SO:tuck");
  FitOptions o;
  o.starts = 1;
  auto d = makeLocalDispatcher(1);
  const auto pre = evaluateChart(p, {0.0});
  const FitResult r = fitChart(p, o, *d);
  const FittedPoint& primary = r.chart[4];
  ASSERT_EQ(primary.measured.right_deg, 0);
  ASSERT_EQ(primary.measured.up_deg, 0);
  std::cerr << "plan: " << surgeryString(p.free, r.value) << ": primary vertical " << pre[4].vertical_pd << " -> "
            << primary.vertical_pd << " Δ, horizontal " << primary.horizontal_pd << " Δ\n";
  EXPECT_GT(std::abs(pre[4].vertical_pd), 3.0);  // the palsy's deviation, so the test can fail
  EXPECT_LE(std::abs(primary.vertical_pd), 1.5);
  EXPECT_LE(std::abs(primary.horizontal_pd), 1.5);
  EXPECT_TRUE(has(errorOf([] { parseOperations("right:SO:tuck:5"); }), "LO-HI"));
  EXPECT_TRUE(has(errorOf([] { parseOperations("right:XY:tuck:0-5"); }), "not a muscle"));
}

using strabo::test::CliRun;
CliRun run(const std::string& args) { return strabo::test::runCli(args, "fit"); }

TEST(FitCli, BadValuesExitTwoAndBadFilesExitOneWithoutOutput) {
  const std::string good = writeFile("good.csv", "gaze_right_deg,gaze_up_deg,vertical_pd\n0,0,3\n");
  const std::string dup = writeFile("dup.csv", "gaze_right_deg,gaze_up_deg,vertical_pd\n0,0,3\n0,0,3\n");
  const fs::path out = tmp("fit.json");
  fs::remove(out);
  const std::string head = "fit " + kIdeal + " --eye right --out " + out.string() + " ";
  CliRun r = run(head + "--hess " + good + " --fixing left --free XY");
  EXPECT_EQ(r.code, 2) << r.err;
  EXPECT_TRUE(has(r.err, "not a muscle")) << r.err;
  r = run(head + "--hess " + good + " --fixing left --free SO --jobs 0");
  EXPECT_EQ(r.code, 2) << r.err;
  r = run(head + "--hess " + good + " --free SO");  // CSV without --fixing
  EXPECT_EQ(r.code, 2) << r.err;
  EXPECT_TRUE(has(r.err, "--fixing is required")) << r.err;
  r = run(head + "--hess " + dup + " --fixing left --free SO");
  EXPECT_EQ(r.code, 1) << r.err;
  EXPECT_TRUE(has(r.err, "appears twice")) << r.err;
  r = run(head + "--hess " + tmp("absent.csv").string() + " --fixing left --free SO");
  EXPECT_EQ(r.code, 1) << r.err;
  EXPECT_FALSE(fs::exists(out));
  fs::remove(good);
  fs::remove(dup);
}

}  // namespace
}  // namespace strabo::fit
