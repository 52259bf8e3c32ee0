// libFuzzer target: arbitrary bytes through the field map readers (io/field_map.hpp: .vti and
// CSV, docs/fields.md), then the interpolation at a few points of and around the grid read.
//
// Findings: a crash, a sanitizer report, a hang (-timeout), or any exception other than
// electrodem::InvalidArgument (ScenarioError derives from it).
#include "electrodem/io/field_map.hpp"
#include "fuzz_common.hpp"

#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <string>
#include <string_view>
#include <typeinfo>

namespace {

using namespace electrodem;

[[noreturn]] void finding(const std::string& what, const std::string& detail) {
  fuzz::finding("fuzz_field_map", what, detail);
}

} // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  // The first byte picks the reader (and for .vti whether an array is named).
  if (size == 0) return 0;
  const std::string_view text(reinterpret_cast<const char*>(data) + 1, size - 1);
  const char* file = data[0] & 1 ? "fuzz.csv" : "fuzz.vti";
  const std::string array = data[0] & 2 ? "E" : "";
  FieldMap m;
  try {
    m = io::parseFieldMap(text, file, data[0] & 1 ? "" : array);
    m.validate();
  } catch (const InvalidArgument&) {
    return 0; // rejected with a message: the expected outcome for bad input
  } catch (const std::exception& e) {
    finding("the reader threw " + std::string(typeid(e).name()), e.what());
  }
  for (const auto outside : {FieldMap::Outside::Zero, FieldMap::Outside::Clamp}) {
    m.outside = outside;
    const Vec3 hi{m.origin.x + m.spacing.x * static_cast<double>(m.dims[0] - 1),
                  m.origin.y + m.spacing.y * static_cast<double>(m.dims[1] - 1),
                  m.origin.z + m.spacing.z * static_cast<double>(m.dims[2] - 1)};
    for (const Vec3& r : {m.origin, hi, 0.5 * (m.origin + hi), 2.0 * hi - m.origin}) (void)m.at(r);
  }
  return 0;
}
