// The YAML that OpenCV's FileStorage and calibration tools write (%YAML:1.0 header, tags such as
// !!opencv-matrix, block and flow collections), through yaml-cpp, as a json::Value tree. We do
// not use OpenCV's own FileStorage parser: it crashes on malformed input, and calibration files
// come from users.
#pragma once

#include <string_view>

#include "formats/text/json.hpp"

namespace mvalign::yaml {

// Plain scalars that read as numbers become numbers, others (and quoted ones) strings; a key
// given twice in a mapping is an error. Errors read "line L: what".
Result<json::Value> parse(std::string_view text);

}  // namespace mvalign::yaml
