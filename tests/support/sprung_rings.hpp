// The shipped idealized model with an axial suspension on each ring, for the tests of the
// ring suspension (the shipped files have free rings: no stiffness attribute).
#pragma once
#include <algorithm>
#include <cmath>
#include <string>

#include "core/units.hpp"
#include "model/model.hpp"
#include "model/urdf.hpp"
#include "strabo_test.hpp"

namespace strabo::test {

/// `file` (in models/) with each idealized ring given Orbit_Norm's pulley stiffness (Miller's
/// Orbit 1.8 normal eye as decoded from the SEE++ example files, docs/reference/anatomy.md
/// §1.3: MR and IR 20 gf/mm, LR and SR 10 gf/mm) and at least critical damping 2·sqrt(k·m)
/// (the shipped 0.0005 mN·s/mm would leave a sprung 1 mg ring ringing at ~2 kHz).
inline Model sprungRingModel(const std::string& file = "normal_idealized.urdf") {
  Model m = readModel(sourcePath("models/" + file));
  for (auto& p : m.pulleys) {
    if (p.kind != PulleyKind::Idealized) continue;
    const bool stiff = p.name == "pulley_MR" || p.name == "pulley_IR";
    p.stiffness_mN_per_mm = units::gfToMilliNewton(stiff ? 20.0 : 10.0);
    p.damping_mNs_per_mm =
        std::max(p.damping_mNs_per_mm, 2.0 * std::sqrt(p.stiffness_mN_per_mm * p.mass_kg));
  }
  return m;
}

}  // namespace strabo::test
