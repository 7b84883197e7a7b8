// A TOML reader for calibration files (Pose2Sim, Anipose) and the daemon's configuration.
// Covers TOML 1.0 except dates and times (refused with a clear error). The document is a
// json::Value tree: tables are objects (in file order), integers and floats are numbers.
#pragma once

#include <string_view>

#include "formats/text/json.hpp"

namespace mvalign::toml {

// Errors read "line L: what".
Result<json::Value> parse(std::string_view text);

}  // namespace mvalign::toml
