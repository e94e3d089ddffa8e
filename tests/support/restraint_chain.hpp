// Test support for models: the orbital restraint as Sklavos et al. 2005's Kelvin chain. Kept
// apart from strabo_test.hpp, which tests linking only strabo_core include (no model headers).
#pragma once
#include "model/model.hpp"

namespace strabo::test {

/// The orbital restraint as Sklavos et al. 2005's plant (Vision Res 45:1525; the globe's
/// return after horizontal displacement fitted by four exponentials, time constants 0.012,
/// 0.099, 0.46 and 7.8 s, the two long ones holding 25 % of the compliance): the model file's
/// first element (13 ms) and three relaxation elements. The abstract gives no split within
/// the two pairs: CHOSEN equal shares, 0.375 / 0.375 / 0.125 / 0.125, and the whole plant's
/// fractions put on the restraint alone (at zero innervation the restraint's 0.5 gf/° is most
/// of the plant's stiffness; Sklavos et al.'s Fig. 9 assumes 0.45 gf/° orbital tissue against
/// 0.03 gf/° of passive muscle). Every static result is unchanged (the chain's static
/// stiffness is the element's).
inline Model withSklavos2005RestraintChain(Model m) {
  m.globe.restraint.relaxation = {{0.375, 0.099}, {0.125, 0.46}, {0.125, 7.8}};
  return m;
}

}  // namespace strabo::test
