// TOML (calibration files of Pose2Sim and Anipose, our configurations) through toml++, as a
// json::Value tree: tables are objects (in key order), integers and floats numbers. Dates and
// times are refused with a clear error (none of our files has one).
#pragma once

#include <string_view>

#include "formats/text/json.hpp"

namespace mvalign::toml {

// Errors read "line L: what".
Result<json::Value> parse(std::string_view text);

}  // namespace mvalign::toml
