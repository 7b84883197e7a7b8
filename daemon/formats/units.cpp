#include "formats/units.hpp"

#include <array>
#include <cmath>
#include <utility>

namespace mvalign {

std::optional<double> metres_per_unit(std::string_view unit) {
  if (unit == "m" || unit == "meters" || unit == "metres") return 1.0;
  if (unit == "cm") return 0.01;
  if (unit == "mm") return 0.001;
  if (unit == "in" || unit == "inch" || unit == "inches") return 0.0254;
  if (unit == "ft" || unit == "feet") return 0.3048;
  // CMU's ASF skeletons (and the BVH conversions of them) store inches / 0.45.
  if (unit == "cmu") return 0.0254 / 0.45;
  return std::nullopt;
}

std::string guess_length_unit(double stature) {
  constexpr std::array<std::pair<const char*, double>, 5> kUnits = {
      {{"m", 1.0}, {"cm", 0.01}, {"mm", 0.001}, {"in", 0.0254}, {"cmu", 0.0254 / 0.45}}};
  std::string best = "m";
  double best_err = 1e300;
  for (const auto& [name, scale] : kUnits) {
    const double err = std::abs(std::log(std::max(stature * scale, 1e-12) / 1.7));
    if (err < best_err) { best_err = err; best = name; }
  }
  return best;
}

}  // namespace mvalign
