#pragma once
// What the output writers share, internal to src/io/output: numbers appended as their shortest
// round-trip text, and JSON's spelling of a number.
#include "electrodem/io/files.hpp"
#include "electrodem/io/output.hpp"

#include <charconv>
#include <cmath>
#include <string>

namespace electrodem::io::internal {

inline void putNumber(std::string& out, double v) {
  char buf[64];
  const auto res = std::to_chars(buf, buf + sizeof buf, v);
  out.append(buf, res.ptr);
}

template <class Int>
void putInt(std::string& out, Int v) {
  char buf[32];
  const auto res = std::to_chars(buf, buf + sizeof buf, v);
  out.append(buf, res.ptr);
}

/// v as a JSON number; NaN and infinities are null.
inline std::string jsonNumber(double v) {
  return std::isfinite(v) ? formatNumber(v) : "null";
}

} // namespace electrodem::io::internal
