// Checked conversion of file-supplied floating-point numbers to integers: a value out of range
// (or NaN) is a data error, never undefined behaviour.
#pragma once

#include <cmath>
#include <limits>
#include <optional>

namespace mvalign {

// The integer nearest below `v` when it lies within [lo, hi] (defaults: the type's range).
template <class Int>
std::optional<Int> to_integer(double v, double lo = static_cast<double>(std::numeric_limits<Int>::lowest()),
                              double hi = static_cast<double>(std::numeric_limits<Int>::max()) * 0.999) {
  if (!std::isfinite(v) || v < lo || v > hi) return std::nullopt;
  return static_cast<Int>(std::floor(v));
}

// Narrowing to float without undefined behaviour: out-of-range values become +-infinity.
inline float to_float(double v) {
  if (std::isnan(v)) return std::numeric_limits<float>::quiet_NaN();
  if (std::abs(v) > static_cast<double>(std::numeric_limits<float>::max()))
    return v > 0 ? std::numeric_limits<float>::infinity() : -std::numeric_limits<float>::infinity();
  return static_cast<float>(v);
}

}  // namespace mvalign
