#include "clinic/clinic.hpp"

#include <Eigen/Geometry>
#include <cmath>
#include <cstdlib>
#include <sstream>

#include "core/error.hpp"
#include "plant/equilibrium.hpp"
#include "plant/mechanics.hpp"

namespace strabo::clinic {

std::vector<std::string> musclesOf(const std::string& name) {
  if (name == "CN3") return {"MR", "SR", "IR", "IO"};
  if (name == "CN4") return {"SO"};
  if (name == "CN6") return {"LR"};
  if (isMuscleName(name)) return {name};
  throw Error("unknown muscle or nerve '" + name + "' (expected LR MR SR IR SO IO, CN3, CN4 or CN6)");
}

namespace {

/// "A=x,B=y" with each value a finite number; `dflt` when "=x" is absent (e.g. "CN6").
std::vector<std::pair<std::string, double>> parseList(const std::string& spec, const std::string& option,
                                                      double dflt, bool allow_default) {
  std::vector<std::pair<std::string, double>> out;
  std::stringstream ss(spec);
  std::string item;
  while (std::getline(ss, item, ',')) {
    if (item.empty()) continue;
    const auto eq = item.find('=');
    double v = dflt;
    if (eq == std::string::npos) {
      if (!allow_default) throw Error(option + ": '" + item + "' must be NAME=value");
    } else {
      char* end = nullptr;
      v = std::strtod(item.c_str() + eq + 1, &end);
      if (eq + 1 >= item.size() || *end != '\0' || !std::isfinite(v))
        throw Error(option + ": '" + item + "' has no valid number after '='");
    }
    out.emplace_back(item.substr(0, eq), v);
  }
  return out;
}

}  // namespace

Model applyPalsy(const Model& in, const std::string& spec) {
  Model m = in;
  for (const auto& [name, residual] : parseList(spec, "--palsy", 0.0, true)) {
    if (residual < 0 || residual > 1) throw Error("--palsy: residual for " + name + " must be in [0, 1]");
    for (const auto& mu : musclesOf(name)) m.updMuscle(mu).innervation_gain *= residual;
  }
  return m;
}

Model applyStiffness(const Model& in, const std::string& spec) {
  Model m = in;
  for (const auto& [name, f] : parseList(spec, "--stiff", 1.0, false)) {
    if (!(f > 0)) throw Error("--stiff: factor for " + name + " must be positive");
    for (const auto& mu : musclesOf(name)) m.updMuscle(mu).passive_factor *= f;
  }
  return m;
}

Model applyWeakness(const Model& in, const std::string& spec) {
  Model m = in;
  for (const auto& [name, f] : parseList(spec, "--weak", 1.0, false)) {
    if (!(f > 0 && f <= 1)) throw Error("--weak: strength factor for " + name + " must be in (0, 1]");
    for (const auto& mu : musclesOf(name)) m.updMuscle(mu).max_force_mN *= f;
  }
  return m;
}

namespace {

/// Unit tangent of the globe at unit point n, pointing towards point p.
Eigen::Vector3d tangentTowards(const Eigen::Vector3d& n, const Eigen::Vector3d& p) {
  Eigen::Vector3d u = p - n * n.dot(p);
  if (u.norm() < 1e-12) throw Error("internal: degenerate direction on the globe");
  return u.normalized();
}

Eigen::Vector3d moveOnGlobe(const Eigen::Vector3d& I, const Eigen::Vector3d& u, double arc_mm, double R) {
  const Eigen::Vector3d n = I.normalized();
  const Eigen::Vector3d axis = n.cross(u).normalized();
  return R * (Eigen::AngleAxisd(arc_mm / R, axis) * n);
}

void shortenTendonThenMuscle(MuscleSpec& mu, double mm, const std::string& what) {
  const double keep = 0.5;  // mm of tendon left at the least (CHOSEN; a tendon cannot vanish)
  const double from_tendon = std::min(mm, mu.tendon_length_mm - keep);
  mu.tendon_length_mm -= std::max(0.0, from_tendon);
  const double rest = mm - std::max(0.0, from_tendon);
  if (rest > 0) mu.relaxed_length_mm -= rest;
  if (!(mu.relaxed_length_mm > 0.3 * (mu.relaxed_length_mm + rest)))
    throw Error(what + " of " + std::to_string(mm) + " mm on " + mu.name + " leaves too little muscle");
}

}  // namespace

Model applySurgery(const Model& in, const std::string& muscle, const std::string& op, double mm) {
  if (!std::isfinite(mm) || mm < 0) throw Error("--surgery: " + muscle + ":" + op + ": millimetres must be >= 0");
  Model m = in;
  MuscleSpec& mu = m.updMuscle(muscle);
  const double R = m.globe.radius_mm;
  // The muscle's primary-position path gives "along the muscle" on the globe.
  const OrbitMechanics mech(in);
  OrbitPose pose;
  pose.pulley_s_mm = mech.equilibratePulleys(Eigen::Quaterniond::Identity());
  std::size_t k = 0;
  while (in.muscles[k].name != muscle) ++k;
  const auto path = mech.paths(pose)[k];
  const Eigen::Vector3d I = mu.insertion_mm.normalized() * R;
  const Eigen::Vector3d towards = path.wrap.wraps ? path.wrap.tangent_point
                                                  : path.points_mm[path.points_mm.size() - 2];
  const Eigen::Vector3d back = tangentTowards(I.normalized(), towards);
  if (op == "recess" || op == "advance") {
    mu.insertion_mm = moveOnGlobe(I, back, op == "recess" ? mm : -mm, R);
  } else if (op == "resect") {
    mu.relaxed_length_mm -= mm;
    if (!(mu.relaxed_length_mm > 0.5 * in.muscle(muscle).relaxed_length_mm))
      throw Error("--surgery: resecting " + std::to_string(mm) + " mm removes over half of " + muscle);
  } else if (op == "tuck" || op == "plicate") {
    shortenTendonThenMuscle(mu, mm, op);
  } else if (op == "faden") {
    mu.insertion_mm = moveOnGlobe(I, back, mm, R);
    shortenTendonThenMuscle(mu, mm, op);
  } else if (op.rfind("transpose-", 0) == 0) {
    const std::string target = op.substr(10);
    if (!isMuscleName(target) || target == muscle)
      throw Error("--surgery: '" + op + "' needs another muscle, e.g. transpose-LR");
    const Eigen::Vector3d J = in.muscle(target).insertion_mm.normalized() * R;
    const double dist = R * std::acos(std::clamp(I.normalized().dot(J.normalized()), -1.0, 1.0));
    if (mm >= dist)
      throw Error("--surgery: transposing " + muscle + " by " + std::to_string(mm) + " mm would pass " +
                  target + "'s insertion (" + std::to_string(dist) + " mm away)");
    mu.insertion_mm = moveOnGlobe(I, tangentTowards(I.normalized(), J), mm, R);
  } else {
    throw Error("--surgery: unknown operation '" + op +
                "' (recess, advance, resect, tuck, plicate, transpose-<MUSCLE>, faden)");
  }
  validateModel(m);
  return m;
}

std::vector<SurgeryStep> parseSurgery(const std::string& spec) {
  std::vector<SurgeryStep> out;
  std::stringstream ss(spec);
  std::string item;
  while (std::getline(ss, item, ',')) {
    if (item.empty()) continue;
    std::vector<std::string> f;
    std::stringstream is(item);
    std::string part;
    while (std::getline(is, part, ':')) f.push_back(part);
    SurgeryStep s;
    if (f.size() == 4) s.eye = f[0], f.erase(f.begin());
    if (f.size() != 3)
      throw Error("--surgery: '" + item + "' must be [EYE:]MUSCLE:OPERATION:MM, e.g. right:SO:tuck:5");
    if (!s.eye.empty() && s.eye != "right" && s.eye != "left" && s.eye != "affected" && s.eye != "fellow")
      throw Error("--surgery: eye '" + s.eye + "' must be right, left, affected or fellow");
    if (!isMuscleName(f[0])) throw Error("--surgery: unknown muscle '" + f[0] + "' in '" + item + "'");
    s.muscle = f[0];
    s.operation = f[1];
    char* end = nullptr;
    s.mm = std::strtod(f[2].c_str(), &end);
    if (f[2].empty() || *end != '\0' || !std::isfinite(s.mm))
      throw Error("--surgery: '" + f[2] + "' in '" + item + "' is not a number of millimetres");
    out.push_back(s);
  }
  return out;
}

std::string yokeOf(const std::string& m) {
  if (m == "LR") return "MR";
  if (m == "MR") return "LR";
  if (m == "SR") return "IO";
  if (m == "IO") return "SR";
  if (m == "IR") return "SO";
  if (m == "SO") return "IR";
  throw Error("no yoke for '" + m + "'");
}

double eyeRelativeHorizontal(double right_deg, EyeSide eye) {
  return eye == EyeSide::Right ? right_deg : -right_deg;
}

namespace {

FixationResult holdOrientation(const OrbitMechanics& mech, const Eigen::Quaterniond& q) {
  const FickAngles f = quaternionToFick(q, mech.model().eye);
  FixationTarget t;
  t.horizontal_deg = f.horizontal_deg;
  t.vertical_deg = f.vertical_deg;
  t.torsion = TorsionMode::Fixed;
  t.torsion_deg = f.torsion_deg;
  return solveFixation(mech, t);
}

}  // namespace

Deviation deviationAt(const BinocularSetup& s, EyeSide fixing, double right_deg, double up_deg) {
  const bool right_fixes = fixing == EyeSide::Right;
  const OrbitMechanics F(right_fixes ? s.right : s.left), N(right_fixes ? s.left : s.right);
  const OrbitMechanics F0(right_fixes ? s.right_normal : s.left_normal),
      N0(right_fixes ? s.left_normal : s.right_normal);
  // Head-fixed target; the Listing orientation is the same head-frame rotation for both eyes.
  const Eigen::Quaterniond q_target =
      listingQuaternion(eyeRelativeHorizontal(right_deg, fixing), up_deg, fixing);
  // The fixing eye fixates the line of sight with Listing's torsion; a paretic eye that cannot
  // hold that torsion fixates with the torsion least effort gives (torsion is not fixated).
  FixationResult fix;
  try {
    fix = holdOrientation(F, q_target);
  } catch (const Error&) {
    FixationTarget t;
    t.horizontal_deg = eyeRelativeHorizontal(right_deg, fixing);
    t.vertical_deg = up_deg;
    t.torsion = TorsionMode::Free;
    fix = solveFixation(F, t);
  }
  std::vector<double> a_nonfixing;
  if (s.hering == HeringMode::Command) {
    // The orientation this command gives a normal fixing eye is the version the brain sends.
    EquilibriumOptions eo;
    eo.initial = q_target;
    const Eigen::Quaterniond q_cmd = solveEquilibrium(F0, fix.strand_innervation, eo).pose.q_HG;
    a_nonfixing = holdOrientation(N0, q_cmd).strand_innervation;
  } else {
    // Strand by strand: a yoke muscle's layer gets the same layer's innervation (a muscle
    // with one value per muscle gets its first strand's).
    const auto& fm = F.model();
    const auto& nm = N.model();
    a_nonfixing.clear();
    for (const auto& mu : nm.muscles) {
      const std::string y = yokeOf(mu.name);
      std::size_t k = 0;
      for (const auto& fmu : fm.muscles) {
        if (fmu.name == y) break;
        k += fmu.strands.size();
      }
      const auto& fy = fm.muscle(y);
      for (const auto& st : mu.strands) {
        std::size_t off = 0;
        for (std::size_t q = 0; q < fy.strands.size(); ++q)
          if (fy.strands[q].name == st.name) off = q;
        a_nonfixing.push_back(fix.strand_innervation[k + off]);
      }
    }
  }
  EquilibriumOptions eo;
  eo.initial = q_target;
  const Eigen::Quaterniond q_n = solveEquilibrium(N, a_nonfixing, eo).pose.q_HG;
  const EyeSide ne = N.model().eye;
  const FickAngles fa = quaternionToFick(q_n, ne), ft = quaternionToFick(q_target, ne);
  Deviation d;
  d.right_deg = right_deg;
  d.up_deg = up_deg;
  d.fixing = fixing;
  d.horizontal_deg = -(fa.horizontal_deg - ft.horizontal_deg);
  d.vertical_deg = (ne == s.affected ? 1.0 : -1.0) * (fa.vertical_deg - ft.vertical_deg);
  d.torsion_deg = fa.torsion_deg - ft.torsion_deg;
  d.non_fixing_q = q_n;
  d.fixing_q = fix.achieved.pose.q_HG;
  return d;
}

}  // namespace strabo::clinic
