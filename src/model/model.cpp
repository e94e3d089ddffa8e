#include "model/model.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>

#include "core/error.hpp"

namespace strabo {

const std::vector<std::string>& muscleNames() {
  static const std::vector<std::string> names{"LR", "MR", "SR", "IR", "SO", "IO"};
  return names;
}

bool isMuscleName(const std::string& name) {
  const auto& n = muscleNames();
  return std::find(n.begin(), n.end(), name) != n.end();
}

const MuscleSpec& Model::muscle(const std::string& name) const {
  for (const auto& m : muscles)
    if (m.name == name) return m;
  throw Error("model '" + this->name + "' has no muscle '" + name + "'");
}

MuscleSpec& Model::updMuscle(const std::string& name) {
  for (auto& m : muscles)
    if (m.name == name) return m;
  throw Error("model '" + this->name + "' has no muscle '" + name + "'");
}

const PulleySpec& Model::pulley(const std::string& name) const {
  const int i = pulleyIndex(name);
  if (i < 0) throw Error("model '" + this->name + "' has no pulley '" + name + "'");
  return pulleys[static_cast<std::size_t>(i)];
}

int Model::pulleyIndex(const std::string& name) const {
  for (std::size_t i = 0; i < pulleys.size(); ++i)
    if (pulleys[i].name == name) return static_cast<int>(i);
  return -1;
}

std::vector<std::string> Model::strandNames() const {
  std::vector<std::string> out;
  for (const auto& m : muscles)
    for (const auto& s : m.strands) out.push_back(s.name.empty() ? m.name : m.name + "_" + s.name);
  return out;
}

std::vector<double> Model::tonicInnervation() const {
  std::vector<double> out;
  for (const auto& m : muscles)
    for (const auto& s : m.strands) out.push_back(s.tonic_innervation);
  return out;
}

bool Model::hasPhysiologicalPulleys() const {
  for (const auto& p : pulleys)
    if (p.kind == PulleyKind::Physiological) return true;
  return false;
}

namespace {

// Insertions are attachment points on the globe surface: allowed radial tolerance (mm).
constexpr double kInsertionRadiusTolerance_mm = 0.05;

std::string where(const Model& m, const std::string& element) {
  return (m.source.empty() ? std::string("model") : "'" + m.source + "'") + ": " + element;
}

void requirePositive(const Model& m, const std::string& element, const std::string& field,
                     double v) {
  if (!std::isfinite(v) || v <= 0) {
    std::ostringstream os;
    os << where(m, element) << ": " << field << " must be a positive finite number, got " << v;
    throw Error(os.str());
  }
}

void requireNonNegative(const Model& m, const std::string& element, const std::string& field,
                        double v) {
  if (!std::isfinite(v) || v < 0) {
    std::ostringstream os;
    os << where(m, element) << ": " << field << " must be a finite number >= 0, got " << v;
    throw Error(os.str());
  }
}

void requireFinite(const Model& m, const std::string& element, const std::string& field,
                   const Eigen::Vector3d& v) {
  if (!v.allFinite())
    throw Error(where(m, element) + ": " + field + " has a non-finite coordinate");
}

void requireOutsideGlobe(const Model& m, const std::string& element, const std::string& field,
                         const Eigen::Vector3d& p) {
  requireFinite(m, element, field, p);
  if (p.norm() <= m.globe.radius_mm + 0.01) {
    std::ostringstream os;
    os << where(m, element) << ": " << field << " (" << p.transpose() << ") mm lies inside the globe "
       << "(|p| = " << p.norm() << " mm, radius " << m.globe.radius_mm << " mm)";
    throw Error(os.str());
  }
}

}  // namespace

void validateModel(const Model& m) {
  if (m.format_version != kModelFormatVersion)
    throw Error(where(m, "<strabo>") + ": unknown format_version " +
                std::to_string(m.format_version) + " (this strabo reads version " +
                std::to_string(kModelFormatVersion) + ")");
  requirePositive(m, "globe", "radius", m.globe.radius_mm);
  requirePositive(m, "globe", "mass", m.globe.mass_kg);
  requirePositive(m, "globe", "inertia", m.globe.inertia_kgmm2);
  requireNonNegative(m, "restraint", "stiffness", m.globe.restraint.stiffness_mNmm_per_rad);
  requireNonNegative(m, "restraint", "damping", m.globe.restraint.damping_mNmms_per_rad);

  const auto& L = m.law;
  requirePositive(m, "muscle_law", "active_width", L.active_width);
  requirePositive(m, "muscle_law", "passive_slope", L.passive_slope);
  requirePositive(m, "muscle_law", "passive_toe_strain", L.passive_toe_strain);
  requirePositive(m, "muscle_law", "leash_strain", L.leash_strain);
  requirePositive(m, "muscle_law", "leash_exponent", L.leash_exponent);
  requirePositive(m, "muscle_law", "hill_a", L.hill_a);
  if (!std::isfinite(L.active_peak_strain) || !std::isfinite(L.passive_slack_strain))
    throw Error(where(m, "muscle_law") + ": strains must be finite");
  if (!(L.eccentric_max >= 1.0) || !std::isfinite(L.eccentric_max))
    throw Error(where(m, "muscle_law") + ": eccentric_max must be >= 1");

  for (const auto& p : m.pulleys) {
    const std::string el = "pulley '" + p.name + "'";
    requireOutsideGlobe(m, el, "position", p.position_mm);
    requireFinite(m, el, "axis", p.axis);
    if (std::abs(p.axis.norm() - 1.0) > 1e-6)
      throw Error(where(m, el) + ": axis must be a unit vector");
    if (p.kind != PulleyKind::Fixed) {
      requirePositive(m, el, "mass", p.mass_kg);
      requirePositive(m, el, "damping", p.damping_mNs_per_mm);
    }
  }

  std::vector<std::string> seen;
  for (const auto& mu : m.muscles) {
    const std::string el = "muscle '" + mu.name + "'";
    if (!isMuscleName(mu.name))
      throw Error(where(m, el) + ": unknown muscle name (expected one of LR MR SR IR SO IO)");
    if (std::find(seen.begin(), seen.end(), mu.name) != seen.end())
      throw Error(where(m, el) + ": muscle defined twice");
    seen.push_back(mu.name);
    requireOutsideGlobe(m, el, "origin", mu.origin_mm);
    requireFinite(m, el, "insertion", mu.insertion_mm);
    if (std::abs(mu.insertion_mm.norm() - m.globe.radius_mm) > kInsertionRadiusTolerance_mm) {
      std::ostringstream os;
      os << where(m, el) << ": insertion is not on the globe: |insertion| = "
         << mu.insertion_mm.norm() << " mm, globe radius " << m.globe.radius_mm
         << " mm (tolerance " << kInsertionRadiusTolerance_mm << " mm)";
      throw Error(os.str());
    }
    requirePositive(m, el, "relaxed_length_mm", mu.relaxed_length_mm);
    requirePositive(m, el, "tendon_length_mm", mu.tendon_length_mm);
    requirePositive(m, el, "cross_section_mm2", mu.cross_section_mm2);
    requirePositive(m, el, "max_force", mu.max_force_mN);
    requirePositive(m, el, "max_velocity", mu.max_velocity_L0_per_s);
    requireNonNegative(m, el, "innervation_gain", mu.innervation_gain);
    if (mu.innervation_gain > 1.0) throw Error(where(m, el) + ": innervation_gain must be in [0, 1]");
    requirePositive(m, el, "passive_factor", mu.passive_factor);
    for (double c : mu.segment_area)
      if (!(c > 0 && c <= 1.0) || !std::isfinite(c))
        throw Error(where(m, el) + ": segment_area values must be in (0, 1]");
    for (const auto& v : mu.via) {
      if (v.is_pulley) {
        if (m.pulleyIndex(v.name) < 0)
          throw Error(where(m, el) + ": via pulley '" + v.name + "' is not defined");
      } else {
        requireOutsideGlobe(m, el, "via point '" + v.name + "'", v.position_mm);
      }
    }
    if (mu.strands.empty()) throw Error(where(m, el) + ": has no <strand>");
    double frac = 0;
    for (const auto& s : mu.strands) {
      const std::string sel = el + " strand '" + s.name + "'";
      requireNonNegative(m, sel, "relaxed_length_mm", s.relaxed_length_mm);
      if (s.inserts_on_pulley) {
        if (mu.via.empty() || !mu.via.front().is_pulley ||
            m.pulley(mu.via.front().name).kind != PulleyKind::Physiological)
          throw Error(where(m, sel) + ": inserts on its pulley, but the muscle's first via point "
                      "is not a physiological pulley");
        if (mu.segment_area.size() > 1)
          throw Error(where(m, sel) + ": serial segments are not available with a layer that "
                      "inserts on its pulley");
      }
      requirePositive(m, sel, "area_fraction", s.area_fraction);
      frac += s.area_fraction;
      if (!std::isfinite(s.tonic_innervation) || s.tonic_innervation < 0 ||
          s.tonic_innervation > 1)
        throw Error(where(m, sel) + ": tonic_innervation must be in [0, 1]");
    }
    if (std::abs(frac - 1.0) > 1e-6)
      throw Error(where(m, el) + ": strand area fractions sum to " + std::to_string(frac) +
                  ", expected 1");
  }
  for (const auto& name : muscleNames())
    if (std::find(seen.begin(), seen.end(), name) == seen.end())
      throw Error(where(m, "<strabo>") + ": required muscle '" + name + "' is missing");
  for (const auto& e : m.elastics) {
    const std::string el = "elastic '" + e.name + "'";
    requirePositive(m, el, "rest_length_mm", e.rest_length_mm);
    requireNonNegative(m, el, "scale", e.scale_mN);
    requireNonNegative(m, el, "exponent", e.exponent);
    for (const ElasticEnd* end : {&e.a, &e.b}) {
      if (e.kind == ElasticSpec::Kind::Coupling && end == &e.b) break;
      requireFinite(m, el, "end position", end->position_mm);
      if (end->kind == ElasticEnd::Kind::Pulley &&
          (m.pulleyIndex(end->pulley) < 0 || m.pulley(end->pulley).kind != PulleyKind::Physiological))
        throw Error(where(m, el) + ": end pulley '" + end->pulley + "' is not a physiological pulley");
    }
    if (e.kind == ElasticSpec::Kind::Coupling) {
      if (!isMuscleName(e.muscle)) throw Error(where(m, el) + ": unknown muscle '" + e.muscle + "'");
      const auto& mu = m.muscle(e.muscle);
      requirePositive(m, el, "attach_mm", e.attach_mm);
      if (e.a.kind != ElasticEnd::Kind::Pulley || mu.via.empty() || mu.via.front().name != e.a.pulley)
        throw Error(where(m, el) + ": a GL-OL coupling joins a muscle's first pulley to its GL");
    }
  }
}

namespace {
Eigen::Vector3d mirrorPoint(const Eigen::Vector3d& p) { return {-p.x(), p.y(), p.z()}; }
}  // namespace

Model mirrorModel(const Model& in) {
  Model out = in;
  out.eye = in.eye == EyeSide::Right ? EyeSide::Left : EyeSide::Right;
  for (auto& mu : out.muscles) {
    mu.origin_mm = mirrorPoint(mu.origin_mm);
    mu.insertion_mm = mirrorPoint(mu.insertion_mm);
    for (auto& v : mu.via) v.position_mm = mirrorPoint(v.position_mm);
  }
  for (auto& p : out.pulleys) {
    p.position_mm = mirrorPoint(p.position_mm);
    p.axis = mirrorPoint(p.axis);  // a polar vector: reflects like a point
  }
  for (auto& e : out.elastics) {
    e.a.position_mm = mirrorPoint(e.a.position_mm);
    e.b.position_mm = mirrorPoint(e.b.position_mm);
  }
  return out;
}

Model modelForEye(const Model& model, EyeSide eye) {
  return model.eye == eye ? model : mirrorModel(model);
}

}  // namespace strabo
