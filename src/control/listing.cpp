#include "control/listing.hpp"

#include <algorithm>
#include <cmath>

#include "control/fixation.hpp"
#include "control/generator.hpp"
#include "control/saccade.hpp"
#include "core/error.hpp"
#include "core/units.hpp"

namespace strabo {

namespace {

Eigen::Vector3d lineOfSight(const Eigen::Quaterniond& q) { return q * Eigen::Vector3d::UnitY(); }

/// φ and θ of one angular velocity at one orientation (see the header).
void tiltOf(const Eigen::Vector3d& w, const Eigen::Quaterniond& q, bool vertical, double& phi,
            double& theta) {
  const Eigen::Vector3d u = w.normalized();
  const Eigen::Vector3d g = lineOfSight(q);
  if (vertical) {  // axis near x; tilt about z (x toward y); θ: rotation of y about +z
    const double s = u.x() >= 0 ? 1.0 : -1.0;
    phi = units::radToDeg(std::atan2(s * u.y(), s * u.x()));
    theta = units::radToDeg(std::atan2(-g.x(), g.y()));
  } else {  // axis near z; tilt about x (z toward −y); θ: rotation of y about +x
    const double s = u.z() >= 0 ? 1.0 : -1.0;
    phi = units::radToDeg(std::atan2(-s * u.y(), s * u.z()));
    theta = units::radToDeg(std::asin(std::clamp(g.z(), -1.0, 1.0)));
  }
}

double sd(const std::vector<double>& x) {
  if (x.empty()) return 0;
  double m = 0, q = 0;
  for (double v : x) m += v;
  m /= static_cast<double>(x.size());
  for (double v : x) q += (v - m) * (v - m);
  return std::sqrt(q / static_cast<double>(x.size()));
}

std::vector<double> gridValues(int n, double range) {
  std::vector<double> v;
  v.reserve(static_cast<std::size_t>(std::max(n, 0)));
  for (int i = 0; i < n; ++i) v.push_back(-range + 2 * range * i / (n - 1));
  return v;
}

}  // namespace

bool velocityAxisTilt(const std::vector<TrajectorySample>& s, bool vertical, double& tilt,
                      double& ecc) {
  double peak = 0;
  for (const auto& x : s) peak = std::max(peak, x.w_HG_H.norm());
  if (units::radToDeg(peak) < 1.0) return false;
  double wsum = 0, ps = 0, ts = 0;
  for (const auto& x : s) {
    const double sp = x.w_HG_H.norm();
    if (sp < 0.5 * peak) continue;
    double p = 0, t = 0;
    tiltOf(x.w_HG_H, x.q_HG, vertical, p, t);
    ps += sp * p;
    ts += sp * t;
    wsum += sp;
  }
  tilt = ps / wsum;
  ecc = ts / wsum;
  return true;
}

double tiltRatio(const std::vector<double>& e, const std::vector<double>& t) {
  // Least-squares slope with an intercept: the half-angle rule is about how the axis turns
  // with eccentricity; a tilt common to every eccentricity (a plant that adds torsional
  // velocity to every vertical movement, say) is the intercept, not part of the ratio.
  const auto n = static_cast<double>(e.size());
  if (e.size() < 2) return 0.0;
  double me = 0, mt = 0;
  for (std::size_t i = 0; i < e.size(); ++i) {
    me += e[i];
    mt += t[i];
  }
  me /= n;
  mt /= n;
  double num = 0, den = 0;
  for (std::size_t i = 0; i < e.size(); ++i) {
    num += (e[i] - me) * (t[i] - mt);
    den += (e[i] - me) * (e[i] - me);
  }
  return den > 1e-12 ? num / den : 0.0;
}

double tiltOffsetDeg(const std::vector<double>& e, const std::vector<double>& t) {
  if (e.empty()) return 0.0;
  const double k = tiltRatio(e, t);
  double me = 0, mt = 0;
  for (std::size_t i = 0; i < e.size(); ++i) {
    me += e[i];
    mt += t[i];
  }
  return (mt - k * me) / static_cast<double>(e.size());
}

ListingResult runListingMovements(const MovementRunner& run, EyeSide eye, const ListingOptions& o) {
  if (o.n_horizontal < 2 || o.n_vertical < 2)
    throw Error("the Listing grid needs at least 2x2 targets");
  if (!(o.range_deg > 0)) throw Error("the Listing grid range must be positive");
  const auto hs = gridValues(o.n_horizontal, o.range_deg),
             vs = gridValues(o.n_vertical, o.range_deg);
  ListingResult res;
  auto record = [&](const std::string& kind, const Eigen::Vector2d& from,
                    const Eigen::Vector2d& to) {
    ListingMovement m;
    m.kind = kind;
    m.from = from;
    m.to = to;
    std::vector<TrajectorySample> s;
    try {
      s = run(from, to);
    } catch (const std::exception& e) {  // e.g. the integrator cannot follow the movement
      m.failure = e.what();
      res.movements.push_back(m);
      return;
    }
    if (s.empty()) throw Error("a Listing movement produced no samples");
    m.end = quaternionToFick(s.back().q_HG, eye);
    m.end_listing_torsion_deg = listingTorsionDeg(s.back().q_HG, eye);
    m.end_error_deg = angleBetweenDeg(s.back().q_HG, listingQuaternion(to.x(), to.y(), eye));
    m.main_sequence_peak_dps = MainSequence::peakVelocityDps(angleBetweenDeg(
        listingQuaternion(from.x(), from.y(), eye), listingQuaternion(to.x(), to.y(), eye)));
    for (const auto& x : s) {
      m.peak_velocity_dps = std::max(m.peak_velocity_dps, units::radToDeg(x.w_HG_H.norm()));
      m.max_listing_torsion_deg =
          std::max(m.max_listing_torsion_deg, std::abs(listingTorsionDeg(x.q_HG, eye)));
    }
    if (kind != "from-primary")
      velocityAxisTilt(s, kind == "vertical", m.axis_tilt_deg, m.eccentricity_deg);
    res.movements.push_back(m);
  };
  for (double v : vs)
    for (double h : hs)
      if (std::abs(h) > 1e-9 || std::abs(v) > 1e-9) record("from-primary", {0, 0}, {h, v});
  for (double h : hs) record("vertical", {h, -o.range_deg}, {h, o.range_deg});
  for (double v : vs) record("horizontal", {-o.range_deg, v}, {o.range_deg, v});
  std::vector<double> ends, eh, th, ev, tv;
  int ok = 0;
  for (const auto& m : res.movements) {
    if (!m.failure.empty()) {
      ++res.failed_movements;
      continue;
    }
    const double ratio = m.peak_velocity_dps / m.main_sequence_peak_dps;
    res.min_peak_ratio = ok ? std::min(res.min_peak_ratio, ratio) : ratio;
    res.max_peak_ratio = ok ? std::max(res.max_peak_ratio, ratio) : ratio;
    res.max_end_error_deg = std::max(res.max_end_error_deg, m.end_error_deg);
    res.mean_end_error_deg += m.end_error_deg;
    ++ok;
    ends.push_back(m.end_listing_torsion_deg);
    res.dynamic.max_listing_torsion_deg =
        std::max(res.dynamic.max_listing_torsion_deg, std::abs(m.end_listing_torsion_deg));
    res.max_transient_torsion_deg =
        std::max(res.max_transient_torsion_deg, m.max_listing_torsion_deg);
    if (m.kind == "vertical") {
      eh.push_back(m.eccentricity_deg);
      th.push_back(m.axis_tilt_deg);
    } else if (m.kind == "horizontal") {
      ev.push_back(m.eccentricity_deg);
      tv.push_back(m.axis_tilt_deg);
    }
  }
  if (ok) res.mean_end_error_deg /= ok;
  res.dynamic.plane_thickness_deg = sd(ends);
  res.dynamic.tilt_ratio_horizontal = tiltRatio(eh, th);
  res.dynamic.tilt_ratio_vertical = tiltRatio(ev, tv);
  res.dynamic.tilt_offset_horizontal_deg = tiltOffsetDeg(eh, th);
  res.dynamic.tilt_offset_vertical_deg = tiltOffsetDeg(ev, tv);
  return res;
}

void addStaticListing(const OrbitMechanics& mech, const ListingOptions& o, ListingResult& res) {
  const auto& model = mech.model();
  const auto hs = gridValues(o.n_horizontal, o.range_deg),
             vs = gridValues(o.n_vertical, o.range_deg);
  std::vector<std::vector<Eigen::Quaterniond>> q(hs.size(),
                                                 std::vector<Eigen::Quaterniond>(vs.size()));
  std::vector<double> tors;
  res.statics.clear();
  for (std::size_t j = 0; j < vs.size(); ++j)
    for (std::size_t i = 0; i < hs.size(); ++i) {
      FixationTarget t;
      t.horizontal_deg = hs[i];
      t.vertical_deg = vs[j];
      t.torsion = TorsionMode::Free;
      const FixationResult f = solveFixation(mech, t);
      q[i][j] = f.achieved.pose.q_HG;
      ListingStaticPoint p;
      p.gaze = {hs[i], vs[j]};
      p.listing_torsion_deg = listingTorsionDeg(q[i][j], model.eye);
      tors.push_back(p.listing_torsion_deg);
      res.statics.push_back(p);
      res.statics_summary.max_listing_torsion_deg =
          std::max(res.statics_summary.max_listing_torsion_deg, std::abs(p.listing_torsion_deg));
    }
  res.statics_summary.plane_thickness_deg = sd(tors);
  // Tilts from successive fixations: the rotation from one to the next is the displacement a
  // slow movement along the grid line would make.
  std::vector<double> eh, th, ev, tv;
  auto step = [](const Eigen::Quaterniond& a, const Eigen::Quaterniond& b, bool vertical,
                 std::vector<double>& e, std::vector<double>& t) {
    const Eigen::Vector3d w = quaternionToRotationVector(b * a.inverse());
    double p = 0, th2 = 0;
    tiltOf(w, a.slerp(0.5, b), vertical, p, th2);
    e.push_back(th2);
    t.push_back(p);
  };
  for (std::size_t i = 0; i < hs.size(); ++i)
    for (std::size_t j = 0; j + 1 < vs.size(); ++j) step(q[i][j], q[i][j + 1], true, eh, th);
  for (std::size_t j = 0; j < vs.size(); ++j)
    for (std::size_t i = 0; i + 1 < hs.size(); ++i) step(q[i][j], q[i + 1][j], false, ev, tv);
  res.statics_summary.tilt_ratio_horizontal = tiltRatio(eh, th);
  res.statics_summary.tilt_ratio_vertical = tiltRatio(ev, tv);
  res.statics_summary.tilt_offset_horizontal_deg = tiltOffsetDeg(eh, th);
  res.statics_summary.tilt_offset_vertical_deg = tiltOffsetDeg(ev, tv);
}

Json listingSummaryJson(const ListingSummary& s) {
  Json j;
  j["plane_thickness_deg"] = roundTo(s.plane_thickness_deg, 4);
  j["max_listing_torsion_deg"] = roundTo(s.max_listing_torsion_deg, 4);
  j["half_angle"] = {{"tilt_ratio_horizontal", roundTo(s.tilt_ratio_horizontal, 4)},
                     {"tilt_ratio_vertical", roundTo(s.tilt_ratio_vertical, 4)},
                     {"tilt_offset_horizontal_deg", roundTo(s.tilt_offset_horizontal_deg, 4)},
                     {"tilt_offset_vertical_deg", roundTo(s.tilt_offset_vertical_deg, 4)}};
  return j;
}

Json listingResultJson(const ListingResult& r) {
  Json d = listingSummaryJson(r.dynamic);
  d["max_transient_torsion_deg"] = roundTo(r.max_transient_torsion_deg, 4);
  d["failed_movements"] = r.failed_movements;
  d["max_end_error_deg"] = roundTo(r.max_end_error_deg, 4);
  d["mean_end_error_deg"] = roundTo(r.mean_end_error_deg, 4);
  d["peak_over_main_sequence"] = {{"min", roundTo(r.min_peak_ratio, 4)},
                                  {"max", roundTo(r.max_peak_ratio, 4)}};
  Json mv = Json::array();
  for (const auto& m : r.movements) {
    Json x;
    x["kind"] = m.kind;
    x["from"] = {{"horizontal_deg", m.from.x()}, {"vertical_deg", m.from.y()}};
    x["to"] = {{"horizontal_deg", m.to.x()}, {"vertical_deg", m.to.y()}};
    if (!m.failure.empty()) {
      x["failure"] = m.failure.substr(0, 200);
      mv.push_back(x);
      continue;
    }
    x["end"] = {{"horizontal_deg", roundTo(m.end.horizontal_deg, 4)},
                {"vertical_deg", roundTo(m.end.vertical_deg, 4)},
                {"torsion_deg", roundTo(m.end.torsion_deg, 4)}};
    x["end_listing_torsion_deg"] = roundTo(m.end_listing_torsion_deg, 4);
    x["end_error_deg"] = roundTo(m.end_error_deg, 4);
    x["peak_velocity_dps"] = roundTo(m.peak_velocity_dps, 2);
    x["main_sequence_peak_dps"] = roundTo(m.main_sequence_peak_dps, 2);
    x["max_listing_torsion_deg"] = roundTo(m.max_listing_torsion_deg, 4);
    if (m.kind != "from-primary") {
      x["eccentricity_deg"] = roundTo(m.eccentricity_deg, 4);
      x["axis_tilt_deg"] = roundTo(m.axis_tilt_deg, 4);
    }
    mv.push_back(x);
  }
  d["movements"] = mv;
  Json st = listingSummaryJson(r.statics_summary);
  Json pts = Json::array();
  for (const auto& p : r.statics)
    pts.push_back({{"horizontal_deg", p.gaze.x()},
                   {"vertical_deg", p.gaze.y()},
                   {"listing_torsion_deg", roundTo(p.listing_torsion_deg, 4)}});
  st["fixations"] = pts;
  Json j;
  j["generator"] = d;
  j["static_least_effort"] = st;
  return j;
}

MovementRunner generatorRunner(const Plant& plant, const NeuralMap& map, double settle_s) {
  return [&plant, &map, settle_s](const Eigen::Vector2d& from, const Eigen::Vector2d& to) {
    SaccadeOptions o;
    o.drive = SaccadeDrive::Generator;
    o.neural_map = &map;
    o.settle_s = settle_s;
    return runSaccade(plant, from.x(), from.y(), to.x(), to.y(), o).samples;
  };
}

}  // namespace strabo
