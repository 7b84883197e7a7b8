// A reader for the YAML that OpenCV's FileStorage and calibration tools write: block mappings by
// indentation, "- " sequences, flow sequences and mappings ([ ... ], { ... }) across lines, tags
// such as !!opencv-matrix (dropped), comments and the %YAML / --- header. Not full YAML (no
// anchors, multi-line scalars or documents after the first). We parse it ourselves because
// OpenCV's FileStorage parser crashes on malformed input, and calibration files come from users.
#pragma once

#include <string_view>

#include "formats/text/json.hpp"

namespace mvalign::yaml {

// Scalars that read as numbers become numbers; others strings. Errors read "line L: what".
Result<json::Value> parse(std::string_view text);

}  // namespace mvalign::yaml
