#include "formats/keypoint_formats.hpp"

#include <array>

#include "formats/file_bytes.hpp"
#include "formats/keypoints_csv.hpp"
#include "formats/mediapipe_json.hpp"
#include "formats/openpose_json.hpp"

namespace mvalign {
namespace {

// The header row of a CSV (comment lines skipped).
std::string_view csv_header(std::string_view head) {
  std::size_t b = 0;
  while (b < head.size() && head[b] == '#') {
    const std::size_t nl = head.find('\n', b);
    if (nl == std::string_view::npos) return {};
    b = nl + 1;
  }
  return head.substr(b, head.find('\n', b) - b);
}

Result<KeypointSequence> read_csv(const std::filesystem::path& path, const KeypointReadOptions& options) {
  Result<KeypointSequence> k = read_keypoints_csv(path);
  if (k && options.rate_hz > 0) k->rate_hz = options.rate_hz;
  return k;
}

constexpr std::array kFormats = {
    KeypointFormat{"keypoints CSV", "a keypoints .csv (frame, <joint>_x, _y, _c columns)",
                   [](const std::filesystem::path&, std::string_view ext, std::string_view head) {
                     const std::string_view h = csv_header(head);
                     return (ext == "csv" || ext == "tsv") && !h.starts_with("video_frame,mocap_time_s") && h.find("_c") != std::string_view::npos;
                   },
                   read_csv},
    KeypointFormat{"MediaPipe pose landmarks JSON", "a MediaPipe landmarks .json or .jsonl (NormalizedLandmarkList frames)",
                   [](const std::filesystem::path&, std::string_view ext, std::string_view head) {
                     return (ext == "json" || ext == "jsonl") && looks_like_mediapipe_landmarks(head);
                   },
                   read_mediapipe_landmarks},
    KeypointFormat{"OpenPose JSON", "an OpenPose .json file or a folder of them",
                   [](const std::filesystem::path& path, std::string_view ext, std::string_view head) {
                     return head.empty() ? std::filesystem::is_directory(path) : ext == "json";
                   },
                   read_openpose},
};

}  // namespace

std::span<const KeypointFormat> keypoint_formats() { return kFormats; }

const KeypointFormat* keypoint_format_of(const std::filesystem::path& path) {
  std::error_code ec;
  const bool folder = std::filesystem::is_directory(path, ec);
  std::string head;
  if (!folder) {
    Result<std::string> h = read_file_head(path);
    if (!h) return nullptr;
    head = std::move(*h);
    if (head.empty()) head = " ";  // an empty file is a file, not a folder
  }
  const std::string ext = file_kind_extension(path);
  for (const KeypointFormat& f : kFormats)
    if (f.recognises(path, ext, head)) return &f;
  return nullptr;
}

std::string keypoint_formats_expected() {
  std::string out;
  for (std::size_t i = 0; i < kFormats.size(); ++i) out += (i ? (i + 1 == kFormats.size() ? " or " : ", ") : "") + std::string(kFormats[i].looks_like);
  return out;
}

}  // namespace mvalign
