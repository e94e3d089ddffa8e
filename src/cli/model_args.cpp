#include "cli/model_args.hpp"

#include <cmath>
#include <cstdlib>
#include <sstream>

#include "core/error.hpp"
#include "core/log.hpp"
#include "clinic/clinic.hpp"
#include "control/physiological.hpp"
#include "model/urdf.hpp"

namespace strabo::cli {

void addModelArgs(CLI::App& app, ModelArgs& a) {
  app.add_option("MODEL", a.path, "model file (URDF with a <strabo> extension)")->required();
  app.add_option("--eye", a.eye, "right|left: the left eye is the model's mirror image")
      ->default_val("right");
  app.add_flag("--strict", a.strict, "unknown model elements are errors, not warnings");
  app.add_option("--log-level", a.log_level, "error|warning|info|debug")->default_val("warning");
  app.add_option("--pulleys", a.pulleys, "pulley hypothesis on this anatomy: fixed | idealized | physiological (default: the model's)");
}

void addClinicalArgs(CLI::App& app, ModelArgs& a) {
  app.add_option("--palsy", a.palsy, "palsy with residual innervation: SO=0, LR=0.3, CN3, CN4=0.2, CN6 (on the --eye eye)");
  app.add_option("--stiff", a.stiff, "restriction/fibrosis, passive stiffness factor: IR=3");
  app.add_option("--weak", a.weak, "weakness, strength factor: LR=0.5");
  app.add_option("--lr-sag", a.lr_sag, "sagging LR (Wei §5.5.4; physiological pulleys): the LR-SR band and upper LR "
                 "suspension keep this fraction of their strength, LR relaxed length +10 % (on the --eye eye)")
      ->check(CLI::Range(1e-6, 1.0));
  app.add_option("--surgery", a.surgery,
                 "[EYE:]MUSCLE:OPERATION:MM,...: recess, advance, resect, tuck, plicate, "
                 "transpose-<MUSCLE>, faden; EYE right|left|affected|fellow (default: the --eye eye)");
}

Model applyClinical(const Model& base, const ModelArgs& a, EyeSide affected) {
  Model m = base;
  if (base.eye == affected) {
    if (!a.palsy.empty()) m = clinic::applyPalsy(m, a.palsy);
    if (!a.stiff.empty()) m = clinic::applyStiffness(m, a.stiff);
    if (!a.weak.empty()) m = clinic::applyWeakness(m, a.weak);
    if (a.lr_sag > 0) m = applyLrSag(m, a.lr_sag);
  }
  for (const auto& st : clinic::parseSurgery(a.surgery)) {
    const EyeSide side = st.eye.empty() || st.eye == "affected" ? affected
                         : st.eye == "fellow" ? (affected == EyeSide::Right ? EyeSide::Left : EyeSide::Right)
                                              : parseEyeSide(st.eye);
    if (side == base.eye) m = clinic::applySurgery(m, st.muscle, st.operation, st.mm);
  }
  return m;
}

Model loadModel(const ModelArgs& a) {
  setLogLevel(parseLogLevel(a.log_level));
  ReadOptions opt;
  opt.strict = a.strict;
  const EyeSide eye = parseEyeSide(a.eye);
  for (const auto& st : clinic::parseSurgery(a.surgery))
    if (st.eye == "fellow" || (!st.eye.empty() && st.eye != "affected" && parseEyeSide(st.eye) != eye))
      throw Error("--surgery: '" + st.muscle + ":" + st.operation + "' names the other eye; this command "
                  "simulates only the --eye eye (use strabo hess for both)");
  Model m = modelForEye(readModel(a.path, opt), eye);
  if (!a.pulleys.empty()) m = applyPulleyHypothesis(m, a.pulleys);
  return applyClinical(m, a, eye);
}

std::vector<double> parseInnervation(const Model& model, const std::string& spec,
                                     std::vector<double> a) {
  if (spec.empty()) return a;
  const auto strands = model.strandNames();
  std::stringstream ss(spec);
  std::string item;
  while (std::getline(ss, item, ',')) {
    const auto eq = item.find('=');
    if (eq == std::string::npos || eq == 0 || eq + 1 >= item.size())
      throw Error("--innervation: '" + item + "' must be NAME=value, NAME=+delta or NAME=-delta");
    const std::string name = item.substr(0, eq);
    const std::string val = item.substr(eq + 1);
    const bool relative = val[0] == '+' || val[0] == '-';
    char* end = nullptr;
    const double x = std::strtod(val.c_str(), &end);
    if (*end != '\0' || !std::isfinite(x))
      throw Error("--innervation: '" + val + "' in '" + item + "' is not a number");
    bool matched = false;
    for (std::size_t i = 0; i < strands.size(); ++i) {
      const bool muscle_match = strands[i] == name || strands[i].rfind(name + "_", 0) == 0;
      if (!muscle_match) continue;
      matched = true;
      a[i] = relative ? a[i] + x : x;
      if (!(a[i] >= 0.0 && a[i] <= 1.0)) {
        std::ostringstream os;
        os << "--innervation: " << strands[i] << " would be " << a[i]
           << "; innervations must lie in [0, 1]";
        throw Error(os.str());
      }
    }
    if (!matched) {
      std::string list;
      for (const auto& s : strands) list += " " + s;
      throw Error("--innervation: unknown muscle or strand '" + name + "' (known:" + list + ")");
    }
  }
  return a;
}

}  // namespace strabo::cli
