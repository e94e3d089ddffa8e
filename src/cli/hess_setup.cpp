#include "cli/hess_setup.hpp"

#include "core/error.hpp"
#include "core/log.hpp"
#include "model/urdf.hpp"

namespace strabo::cli {

void addHessArgs(CLI::App& app, HessArgs& h, bool chart) {
  addModelArgs(app, h.margs);
  addClinicalArgs(app, h.margs);
  app.add_option("--fellow", h.fellow, "model of the fellow eye (mirrored to the other side; default MODEL "
                 "without the flags); it is also Hering's normal reference unless --reference is given");
  app.add_option("--reference", h.reference, "the normal eye Hering's command is computed for (mirrored to "
                 "each side): give it when MODEL itself is pathological (default: --fellow, else MODEL)");
  app.add_option("--fixing", h.fixing, "right | left | healthy | affected")->default_val("healthy");
  app.add_option("--hering", h.hering, "command | literal")->default_val("command");
  if (!chart) return;
  app.add_option("--grid", h.grid, "NxN gazes, N odd, 3 to 9 (3x3, 5x5, 7x7, 9x9)")->default_val("3x3");
  app.add_option("--range", h.range, "degrees to each side of primary")->default_val(20);
  app.add_option("--head-tilt", h.head_tilt_deg, "head tilt in degrees, + = towards the right shoulder (both "
                 "eyes' targets carry the ocular counter-roll, gain 0.15)")->default_val(0);
}

HessSetup buildHessSetup(const HessArgs& h) {
  const ModelArgs& margs = h.margs;
  setLogLevel(parseLogLevel(margs.log_level));
  ReadOptions ro;
  ro.strict = margs.strict;
  HessSetup out;
  const EyeSide affected = parseEyeSide(margs.eye);
  const EyeSide other = affected == EyeSide::Right ? EyeSide::Left : EyeSide::Right;
  out.n = 0;
  if (h.grid.size() == 3 && h.grid[1] == 'x' && h.grid[0] == h.grid[2] && h.grid[0] >= '3' && h.grid[0] <= '9' &&
      (h.grid[0] - '0') % 2 == 1)
    out.n = h.grid[0] - '0';
  if (!out.n) throw Error("--grid must be NxN with N odd from 3 to 9 (3x3, 5x5, 7x7, 9x9), got '" + h.grid + "'");
  if (!(h.range > 0 && h.range <= 40)) throw Error("--range must be in (0, 40] degrees");
  if (!(std::abs(h.head_tilt_deg) <= 60)) throw Error("--head-tilt must be in [-60, 60] degrees");
  clinic::BinocularSetup& s = out.setup;
  if (h.hering == "literal") s.hering = clinic::HeringMode::Literal;
  else if (h.hering != "command") throw Error("--hering must be command or literal");
  s.affected = affected;
  if (h.fixing == "healthy") out.fixing = other;
  else if (h.fixing == "affected") out.fixing = affected;
  else if (h.fixing == "right" || h.fixing == "left") out.fixing = parseEyeSide(h.fixing);
  else throw Error("--fixing must be right, left, healthy or affected, got '" + h.fixing + "'");
  // Surgery steps are checked before the (slow) physiological build.
  (void)parseSurgery(margs.surgery);
  const Model base = readModel(margs.path, ro);
  const Model fellow_base = h.fellow.empty() ? base : readModel(h.fellow, ro);
  const Model aff0 = withPulleys(modelForEye(base, affected), margs.pulleys);
  const Model fel0 = withPulleys(modelForEye(fellow_base, other), margs.pulleys);
  // Hering's reference: the normal eye on each side.
  out.reference_path = !h.reference.empty() ? h.reference : !h.fellow.empty() ? h.fellow : margs.path;
  Model ref_aff = aff0, ref_fel = fel0;
  if (!h.reference.empty() || !h.fellow.empty()) {
    const Model ref = h.reference.empty() ? fellow_base : readModel(h.reference, ro);
    ref_aff = withPulleys(modelForEye(ref, affected), margs.pulleys);
    ref_fel = withPulleys(modelForEye(ref, other), margs.pulleys);
  }
  const Model aff = applyClinical(aff0, margs, affected), fel = applyClinical(fel0, margs, affected);
  (affected == EyeSide::Right ? s.right : s.left) = aff;
  (affected == EyeSide::Right ? s.left : s.right) = fel;
  (affected == EyeSide::Right ? s.right_normal : s.left_normal) = ref_aff;
  (affected == EyeSide::Right ? s.left_normal : s.right_normal) = ref_fel;
  return out;
}

}  // namespace strabo::cli
