// The 2D keypoint formats we read, one entry each: how a file or folder is recognised and how
// it is read. A new format is a reader of its own and one entry in keypoint_formats.cpp
// (ARCHITECTURE.md, "Adding a keypoint format").
#pragma once

#include <filesystem>
#include <string>
#include <string_view>

#include "core/sequence.hpp"
#include "core/status.hpp"

namespace mvalign {

struct KeypointReadOptions {
  std::string layout = "auto";   // a name from keypoint_layouts(), or "auto" (from the point count)
  double rate_hz = 0;            // video rate when known (OpenPose JSON does not carry it) [Hz]
  // Image size for formats whose coordinates are normalised to the image (MediaPipe) [px].
  int image_width_px = 0, image_height_px = 0;
};

// What a format is recognised by: a folder, or a file's extension (file_kind_extension) and
// first bytes (read_file_head).
struct KeypointProbe {
  bool folder = false;
  std::string_view extension;
  std::string_view head;
};

struct KeypointFormat {
  std::string_view name;         // "OpenPose JSON"
  std::string_view looks_like;   // for messages: "a .json file or a folder of them"
  bool (*recognises)(const KeypointProbe& probe);
  Result<KeypointSequence> (*read)(const std::filesystem::path& path, const KeypointReadOptions& options);
};

// The formats are tried in the order of their table: the first that recognises a path reads it.
const KeypointFormat* keypoint_format_of(const KeypointProbe& probe);
const KeypointFormat* keypoint_format_of(const std::filesystem::path& path);  // probes it
// What the formats look like, for a message that none recognised a path.
std::string keypoint_formats_expected();

}  // namespace mvalign
