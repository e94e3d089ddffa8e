#include "core/units.hpp"

#include <cmath>

namespace strabo::units {
double degToPrismDioptre(double deg) { return 100.0 * std::tan(degToRad(deg)); }
}  // namespace strabo::units
