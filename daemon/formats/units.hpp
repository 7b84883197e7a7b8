// Length units and up-axis conventions at the file boundary.
#pragma once

#include <Eigen/Core>
#include <optional>
#include <string>
#include <string_view>

namespace mvalign {

// Metres per unit for "m", "cm", "mm", "in"/"inch", "ft", "cmu" (CMU ASF: inch / 0.45);
// nullopt for anything else.
std::optional<double> metres_per_unit(std::string_view unit);

// The unit that makes a standing person's height (in file units) most human: closest to 1.7 m
// on a log scale among m, cm, mm, in and cmu. For files that do not state their unit (BVH, CSV).
std::string guess_length_unit(double stature_in_file_units);

// Converts a point from a Y-up right-handed frame to our Z-up right-handed world:
// (x, y, z) -> (x, -z, y), a +90 degree rotation about x.
inline Eigen::Vector3d y_up_to_z_up(const Eigen::Vector3d& p) { return {p.x(), -p.z(), p.y()}; }

}  // namespace mvalign
