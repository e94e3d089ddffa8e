#include "core/json.hpp"

#include <cmath>

#include "core/error.hpp"
#include "core/io.hpp"

namespace strabo {

void writeJsonAtomic(const std::string& path, const Json& j) {
  writeFileAtomic(path, j.dump(2) + "\n");
}

Json readJsonFile(const std::string& path) {
  const std::string text = readFile(path);
  try {
    return Json::parse(text);
  } catch (const nlohmann::json::exception& e) {
    throw Error("'" + path + "' is not valid JSON: " + e.what());
  }
}

double roundTo(double value, int decimals) {
  if (!std::isfinite(value)) return value;
  const double s = std::pow(10.0, decimals);
  return std::round(value * s) / s;
}

}  // namespace strabo
