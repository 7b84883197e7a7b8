#include "formats/keypoint_formats.hpp"

#include <array>

#include "formats/file_bytes.hpp"
#include "formats/keypoints_csv.hpp"
#include "formats/mediapipe_json.hpp"
#include "formats/openpose_json.hpp"
#include "formats/text/delimited.hpp"

namespace mvalign {
namespace {

Result<KeypointSequence> read_csv(const std::filesystem::path& path, const KeypointReadOptions& options) {
  Result<KeypointSequence> k = read_keypoints_csv(path);
  if (k && options.rate_hz > 0) k->rate_hz = options.rate_hz;
  return k;
}

constexpr std::array kFormats = {
    KeypointFormat{"keypoints CSV", "a keypoints .csv (frame, <joint>_x, _y, _c columns)",
                   [](const KeypointProbe& p) {
                     const std::string_view h = text::header_row(p.head);
                     return (p.extension == "csv" || p.extension == "tsv") && !h.starts_with("video_frame,mocap_time_s") &&
                            h.find("_c") != std::string_view::npos;
                   },
                   read_csv},
    KeypointFormat{"MediaPipe pose landmarks JSON", "a MediaPipe landmarks .json or .jsonl (NormalizedLandmarkList frames)",
                   [](const KeypointProbe& p) { return (p.extension == "json" || p.extension == "jsonl") && looks_like_mediapipe_landmarks(p.head); },
                   read_mediapipe_landmarks},
    KeypointFormat{"OpenPose JSON", "an OpenPose .json file or a folder of them",
                   [](const KeypointProbe& p) { return p.folder || p.extension == "json"; },
                   read_openpose},
};

}  // namespace

const KeypointFormat* keypoint_format_of(const KeypointProbe& probe) {
  for (const KeypointFormat& f : kFormats)
    if (f.recognises(probe)) return &f;
  return nullptr;
}

const KeypointFormat* keypoint_format_of(const std::filesystem::path& path) {
  std::error_code ec;
  if (std::filesystem::is_directory(path, ec)) return keypoint_format_of(KeypointProbe{true, {}, {}});
  Result<std::string> head = read_file_head(path);
  if (!head) return nullptr;
  const std::string ext = file_kind_extension(path);
  return keypoint_format_of(KeypointProbe{false, ext, *head});
}

std::string keypoint_formats_expected() {
  std::string out;
  for (std::size_t i = 0; i < kFormats.size(); ++i) out += (i ? (i + 1 == kFormats.size() ? " or " : ", ") : "") + std::string(kFormats[i].looks_like);
  return out;
}

}  // namespace mvalign
