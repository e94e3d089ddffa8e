// libFuzzer target: the model reader (XML bounds, the URDF part, the <strabo> extension,
// validation). Property: no crash, no hang, only strabo::Error for bad input; a model that
// reads writes back to text that reads again.
#include <cstdint>
#include <cstdlib>
#include <string>

#include "core/error.hpp"
#include "core/log.hpp"
#include "model/urdf.hpp"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  strabo::setLogLevel(strabo::LogLevel::Error);
  const std::string xml(reinterpret_cast<const char*>(data), size);
  strabo::Model m;
  try {
    m = strabo::readModelFromString(xml, "fuzz.urdf");
  } catch (const strabo::Error&) {
    return 0;
  }
  try {
    strabo::readModelFromString(strabo::writeModelToString(m), "fuzz-roundtrip.urdf");
  } catch (const strabo::Error& e) {
    std::fprintf(stderr, "a model that reads does not read back after writing: %s\n", e.what());
    std::abort();
  }
  return 0;
}
