#include "formats/mediapipe_json.hpp"

#include <algorithm>
#include <cmath>

#include "core/keypoint_layouts.hpp"
#include "formats/file_bytes.hpp"
#include "formats/text/json.hpp"

namespace mvalign {
namespace {

constexpr int kPoints = 33;

// One frame's landmarks as (x, y, confidence) in pixels; empty without a detection.
Result<std::vector<float>> frame_points(const json::Value& frame, int width, int height, const std::string& where) {
  if (!frame.is_object()) return parse_error(where + ": a frame must be an object with \"landmark\"");
  const json::Value* list = frame.find("landmark");
  if (!list) return std::vector<float>{};
  if (!list->is_array()) return parse_error(where + ": \"landmark\" must be an array");
  if (list->array().empty()) return std::vector<float>{};
  if (list->array().size() != kPoints)
    return parse_error(where + ": " + std::to_string(list->array().size()) + " landmarks, MediaPipe Pose has " + std::to_string(kPoints));
  std::vector<float> xyc;
  for (const json::Value& l : list->array()) {
    const json::Value *x = l.find("x"), *y = l.find("y"), *v = l.find("visibility");
    if (!x || !y || !x->is_number() || !y->is_number()) return parse_error(where + ": a landmark without numeric x and y");
    const double c = v && v->is_number() ? v->number() : 1.0;
    xyc.push_back(static_cast<float>(x->number() * width));
    xyc.push_back(static_cast<float>(y->number() * height));
    xyc.push_back(static_cast<float>(std::isfinite(c) ? std::clamp(c, 0.0, 1.0) : 0.0));
  }
  return xyc;
}

// The frames of a file: a JSON array, or one JSON value per non-empty line.
Result<std::vector<json::Value>> frames_of(std::string_view text, const std::string& name) {
  std::size_t b = text.find_first_not_of(" \t\r\n");
  if (b != std::string_view::npos && text[b] == '[') {
    Result<json::Value> doc = json::parse(text);
    if (!doc) return parse_error(name + ": " + doc.status().message());
    return doc->array();
  }
  std::vector<json::Value> out;
  int line_no = 0;
  for (std::size_t at = 0; at < text.size();) {
    const std::size_t nl = std::min(text.find('\n', at), text.size());
    const std::string_view line = text.substr(at, nl - at);
    ++line_no;
    at = nl + 1;
    if (line.find_first_not_of(" \t\r") == std::string_view::npos) continue;
    Result<json::Value> v = json::parse(line);
    if (!v) return parse_error(name + ": line " + std::to_string(line_no) + ": " + v.status().message());
    out.push_back(std::move(*v));
  }
  return out;
}

}  // namespace

bool looks_like_mediapipe_landmarks(std::string_view head) {
  const std::size_t landmark = head.find("\"landmark\"");
  return landmark != std::string_view::npos && landmark < head.find("\"people\"");
}

Result<KeypointSequence> parse_mediapipe_landmarks(std::string_view text, std::string_view name_view, const KeypointReadOptions& options) {
  const std::string name(name_view);
  if (options.image_width_px <= 0 || options.image_height_px <= 0)
    return invalid_argument(name + ": MediaPipe landmarks are normalised to the image: give the image size (mvalign align --image-size WxH)");
  Result<std::vector<json::Value>> frames = frames_of(text, name);
  if (!frames) return frames.status();
  const KeypointLayout* layout = find_keypoint_layout("mediapipe33");
  KeypointSequence out;
  out.source.path = name;
  out.source.format = "mediapipe-json";
  out.layout = layout->name;
  out.rate_hz = options.rate_hz;
  out.image_width_px = options.image_width_px;
  out.image_height_px = options.image_height_px;
  for (std::size_t f = 0; f < frames->size(); ++f) {
    Result<std::vector<float>> xyc = frame_points((*frames)[f], options.image_width_px, options.image_height_px, name + ": frame " + std::to_string(f));
    if (!xyc) return xyc.status();
    out.frame_index.push_back(static_cast<std::int64_t>(f));
    out.person_count.push_back(xyc->empty() ? 0 : 1);
    for (int j = 0; j < kJointCount; ++j) out.keypoints.push_back(xyc->empty() ? Keypoint2{} : map_keypoint(*layout, xyc->data(), joint_at(j)));
  }
  if (out.frame_index.empty()) return parse_error(name + ": no frames");
  return out;
}

Result<KeypointSequence> read_mediapipe_landmarks(const std::filesystem::path& path, const KeypointReadOptions& options) {
  return parse_file(path, [&](std::string_view text, std::string_view name) { return parse_mediapipe_landmarks(text, name, options); });
}

}  // namespace mvalign
