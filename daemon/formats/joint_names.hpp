// Canonical joints found by name in skeletons (BVH) and labelled point sets (TRC, CSV, C3D with
// joint centres). Matching ignores case, '_', '-', ' ', '.' and any "Subject:" prefix.
#pragma once

#include <array>
#include <functional>
#include <map>
#include <string>
#include <string_view>

#include "core/joints.hpp"
#include "core/status.hpp"

namespace mvalign {

std::string normalise_joint_name(std::string_view name);

// For each canonical joint, the index of the first matching name (-1 when none). `overrides`
// maps canonical names to source names and wins over the built-in aliases; `find` returns the
// index of a source name or -1.
Result<std::array<int, kJointCount>> assign_joints_by_name(
    const std::function<int(std::string_view)>& find,
    const std::map<std::string, std::string>& overrides);

// Comma-separated canonical names whose index is -1.
std::string missing_joints(const std::array<int, kJointCount>& assignment);

}  // namespace mvalign
