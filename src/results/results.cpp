#include "results/results.hpp"

#include <array>

#include "core/error.hpp"
#include "core/rotation.hpp"
#include "core/units.hpp"

namespace strabo {

using units::milliNewtonToGf;

Json vec3Json(const Eigen::Vector3d& v, int d) {
  return Json::array({roundTo(v.x(), d), roundTo(v.y(), d), roundTo(v.z(), d)});
}

Json orientationJson(const Eigen::Quaterniond& q, EyeSide eye) {
  const FickAngles f = quaternionToFick(q, eye);
  Json j;
  j["horizontal_deg"] = roundTo(f.horizontal_deg, 5);
  j["vertical_deg"] = roundTo(f.vertical_deg, 5);
  j["torsion_deg"] = roundTo(f.torsion_deg, 5);
  j["listing_torsion_deg"] = roundTo(listingTorsionDeg(q, eye), 5);
  return j;
}

Json quaternionJson(const Eigen::Quaterniond& q_in) {
  Eigen::Quaterniond q = q_in.normalized();
  if (q.w() < 0) q.coeffs() = -q.coeffs();
  return Json::array({roundTo(q.w(), 8), roundTo(q.x(), 8), roundTo(q.y(), 8), roundTo(q.z(), 8)});
}

Json innervationJson(const Model& model, const std::vector<double>& a) {
  Json j = Json::object();
  std::size_t k = 0;
  for (const auto& mu : model.muscles) {
    bool same = true;
    for (std::size_t s = 1; s < mu.strands.size(); ++s) same = same && a[k + s] == a[k];
    if (same) {
      j[mu.name] = roundTo(a[k], 6);
    } else {
      for (std::size_t s = 0; s < mu.strands.size(); ++s)
        j[mu.name + "_" + mu.strands[s].name] = roundTo(a[k + s], 6);
    }
    k += mu.strands.size();
  }
  return j;
}

Json musclesJson(const Model& model, const OrbitEvaluation& ev) {
  Json j = Json::object();
  for (std::size_t m = 0; m < model.muscles.size(); ++m) {
    const auto& st = ev.muscles[m];
    Json e;
    e["force_gf"] = roundTo(milliNewtonToGf(st.tension_mN), 4);
    e["active_gf"] = roundTo(milliNewtonToGf(st.active_mN), 4);
    e["passive_gf"] = roundTo(milliNewtonToGf(st.passive_mN), 4);
    e["length_mm"] = roundTo(st.path_length_mm, 4);
    e["muscle_length_mm"] = roundTo(st.muscle_length_mm, 4);
    e["strain"] = roundTo(st.strain, 5);
    if (st.ol_tension_mN != 0 || st.ol_strain != 0) {
      e["ol_force_gf"] = roundTo(milliNewtonToGf(st.ol_tension_mN), 4);
      e["ol_strain"] = roundTo(st.ol_strain, 5);
    }
    e["moment_arm_mm"] = vec3Json(st.wrap.tangent_point.cross(st.wrap.pull_direction));
    e["wraps"] = st.wrap.wraps;
    e["contact_arc_mm"] = roundTo(st.wrap.arc_angle_rad * model.globe.radius_mm, 4);
    j[model.muscles[m].name] = e;
  }
  return j;
}

Json pulleysJson(const OrbitMechanics& mech, const OrbitPose& pose, const OrbitEvaluation* ev) {
  const auto& model = mech.model();
  Json j = Json::object();
  for (const auto& mu : model.muscles)
    for (const auto& v : mu.via) {
      if (!v.is_pulley) continue;
      const int i = model.pulleyIndex(v.name);
      const auto k = static_cast<std::size_t>(i);
      const auto& spec = model.pulleys[k];
      Json e;
      e["kind"] = spec.kind == PulleyKind::Idealized ? "idealized" : spec.kind == PulleyKind::Fixed ? "fixed" : "physiological";
      e["position_mm"] = vec3Json(mech.pulleyPosition(i, pose));
      if (spec.kind == PulleyKind::Physiological)
        e["displacement_mm"] = vec3Json(k < pose.pulley_d_mm.size() ? pose.pulley_d_mm[k] : Eigen::Vector3d::Zero());
      else
        e["displacement_mm"] = roundTo(k < pose.pulley_s_mm.size() ? pose.pulley_s_mm[k] : 0.0, 5);
      if (ev && spec.kind != PulleyKind::Physiological)
        e["axial_force_gf"] = roundTo(milliNewtonToGf(ev->pulley_axial_force_mN[k]), 6);
      if (ev && spec.kind == PulleyKind::Physiological)
        e["residual_force_gf"] = roundTo(milliNewtonToGf(ev->pulley_force_H_mN[k].norm()), 6);
      j[mu.name] = e;
    }
  return j;
}

Json elasticsJson(const Model& model, const OrbitEvaluation& ev) {
  Json sus = Json::object(), cpl = Json::object(), bands = Json::object();
  for (std::size_t k = 0; k < model.elastics.size(); ++k) {
    const auto& e = model.elastics[k];
    Json x;
    x["length_mm"] = roundTo(ev.elastic_length_mm[k], 4);
    x["rest_length_mm"] = roundTo(e.rest_length_mm, 4);
    x["force_gf"] = roundTo(milliNewtonToGf(ev.elastic_tension_mN[k]), 5);
    (e.kind == ElasticSpec::Kind::Suspension ? sus : e.kind == ElasticSpec::Kind::Coupling ? cpl : bands)[e.name] = x;
  }
  Json j;
  j["suspensions"] = sus;
  j["couplings"] = cpl;
  j["bands"] = bands;
  return j;
}

OrbitEvaluation staticEvaluation(const OrbitMechanics& mech, const OrbitPose& pose,
                                 const std::vector<double>& a) {
  OrbitRates rates;
  rates.pulley_v_mm_s.assign(pose.pulley_s_mm.size(), 0.0);
  return mech.evaluate(pose, rates, a, EvaluationOptions{false, false, false});
}

Json stateJson(const OrbitMechanics& mech, const OrbitPose& pose, const std::vector<double>& a) {
  const auto& model = mech.model();
  const OrbitEvaluation ev = staticEvaluation(mech, pose, a);
  Json j;
  j["achieved"] = orientationJson(pose.q_HG, model.eye);
  j["quaternion"] = quaternionJson(pose.q_HG);
  j["innervation"] = innervationJson(model, a);
  j["muscles"] = musclesJson(model, ev);
  j["pulleys"] = pulleysJson(mech, pose, &ev);
  return j;
}

CsvTable trajectoryTable(const Model& model, const std::vector<TrajectorySample>& samples) {
  CsvTable t;
  t.columns = {"t_s", "horizontal_deg", "vertical_deg", "torsion_deg", "qw", "qx", "qy", "qz"};
  for (const auto& s : model.strandNames()) t.columns.push_back("a_" + s);
  for (const auto& smp : samples) {
    Eigen::Quaterniond q = smp.q_HG.normalized();
    if (q.w() < 0) q.coeffs() = -q.coeffs();
    const FickAngles f = quaternionToFick(q, model.eye);
    std::vector<double> row{smp.t_s, f.horizontal_deg, f.vertical_deg, f.torsion_deg,
                            q.w(), q.x(), q.y(), q.z()};
    row.insert(row.end(), smp.innervation.begin(), smp.innervation.end());
    t.rows.push_back(std::move(row));
  }
  return t;
}

CsvTable motionTable(const Model& model, const std::vector<TrajectorySample>& samples,
                     const std::vector<Eigen::Quaterniond>* desired) {
  CsvTable t = trajectoryTable(model, samples);
  const std::size_t n = samples.size();
  for (const char* c : {"horizontal_dps", "vertical_dps", "torsion_dps"}) t.columns.push_back(c);
  if (desired) for (const char* c : {"target_horizontal_deg", "target_vertical_deg", "target_torsion_deg"}) t.columns.push_back(c);
  for (std::size_t i = 0; i < n; ++i) {
    const std::size_t a = i > 0 ? i - 1 : 0, b = i + 1 < n ? i + 1 : n - 1;
    const double dt = samples[b].t_s - samples[a].t_s;
    for (int k = 1; k <= 3; ++k)
      t.rows[i].push_back(dt > 0 ? (t.rows[b][static_cast<std::size_t>(k)] - t.rows[a][static_cast<std::size_t>(k)]) / dt : 0.0);
    if (desired) {
      const FickAngles f = quaternionToFick((*desired)[i], model.eye);
      t.rows[i].insert(t.rows[i].end(), {f.horizontal_deg, f.vertical_deg, f.torsion_deg});
    }
  }
  return t;
}

namespace {
/// Lengths of the three thirds (mm) of muscle m at an evaluation.
std::array<double, 3> thirds(const MuscleSpec& mu, const MusclePathState& st) {
  std::array<double, 3> out{};
  if (st.segment_strain.size() == 3) {
    for (int k = 0; k < 3; ++k) out[static_cast<std::size_t>(k)] = mu.relaxed_length_mm / 3 * (1 + st.segment_strain[static_cast<std::size_t>(k)]);
  } else {
    out.fill(st.muscle_length_mm / 3);
  }
  return out;
}
}  // namespace

void appendThirdsStretch(const OrbitMechanics& mech, const std::vector<TrajectorySample>& samples,
                         const std::vector<std::string>& names, CsvTable& table) {
  const auto& model = mech.model();
  OrbitPose p0;
  p0.pulley_s_mm = mech.equilibratePulleys(p0.q_HG);
  const OrbitEvaluation ref = staticEvaluation(mech, p0, model.tonicInnervation());
  std::vector<std::size_t> idx;
  for (const auto& n : names) {
    std::size_t m = 0;
    while (m < model.muscles.size() && model.muscles[m].name != n) ++m;
    if (m == model.muscles.size()) throw Error("no muscle '" + n + "' for the stretch ratios");
    idx.push_back(m);
    for (const char* part : {"_posterior_stretch", "_middle_stretch", "_anterior_stretch"}) table.columns.push_back(n + part);
  }
  for (std::size_t i = 0; i < samples.size(); ++i) {
    const auto& smp = samples[i];
    OrbitPose pose;
    pose.q_HG = smp.q_HG;
    pose.pulley_s_mm = smp.pulley_s_mm;
    OrbitRates rates;
    rates.w_HG_H = smp.w_HG_H;
    rates.pulley_v_mm_s = smp.pulley_v_mm_s;
    const OrbitEvaluation ev = mech.evaluate(pose, rates, smp.innervation);
    for (std::size_t m : idx) {
      const auto now = thirds(model.muscles[m], ev.muscles[m]), base = thirds(model.muscles[m], ref.muscles[m]);
      for (int k = 0; k < 3; ++k) table.rows[i].push_back(now[static_cast<std::size_t>(k)] / base[static_cast<std::size_t>(k)]);
    }
  }
}

}  // namespace strabo
