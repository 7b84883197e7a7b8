#include "formats/openpose_json.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "core/numeric.hpp"
#include "formats/file_bytes.hpp"
#include "formats/text/json.hpp"

namespace mvalign {

std::int64_t frame_number_from_name(std::string_view name) {
  std::int64_t value = -1;
  for (std::size_t i = 0; i < name.size();) {
    if (std::isdigit(static_cast<unsigned char>(name[i]))) {
      std::int64_t v = 0;
      std::size_t j = i;
      while (j < name.size() && std::isdigit(static_cast<unsigned char>(name[j])) && j - i < 18) v = v * 10 + (name[j++] - '0');
      value = v;
      i = j;
    } else {
      ++i;
    }
  }
  return value;
}

Result<OpenPoseFrame> parse_openpose_frame(std::string_view text, std::string_view name) {
  const std::string where(name);
  Result<json::Value> frame_people = json::parse_array_member(text, where, "people", "OpenPose JSON");
  if (!frame_people) return frame_people.status();
  const json::Value* people = &*frame_people;
  OpenPoseFrame out;
  for (std::size_t p = 0; p < people->array().size(); ++p) {
    const json::Value& person = people->array()[p];
    const json::Value* kp = person.find("pose_keypoints_2d");
    if (!kp || !kp->is_array())
      return parse_error(where + ": people[" + std::to_string(p) + "] has no pose_keypoints_2d array");
    if (kp->array().size() % 3 != 0)
      return parse_error(where + ": people[" + std::to_string(p) + "].pose_keypoints_2d has " +
                         std::to_string(kp->array().size()) + " numbers, not a multiple of 3");
    std::vector<float> xyc;
    xyc.reserve(kp->array().size());
    for (std::size_t i = 0; i < kp->array().size(); ++i) {
      const json::Value& v = kp->array()[i];
      if (!v.is_number() && !v.is_null())
        return parse_error(where + ": people[" + std::to_string(p) + "].pose_keypoints_2d[" + std::to_string(i) + "] is not a number");
      xyc.push_back(v.is_number() ? to_float(v.number()) : std::nanf(""));
    }
    int id = -1;
    if (const json::Value* pid = person.find("person_id")) {
      if (pid->is_number()) id = to_integer<int>(pid->number()).value_or(-1);
      else if (pid->is_array() && !pid->array().empty() && pid->array()[0].is_number())
        id = to_integer<int>(pid->array()[0].number()).value_or(-1);
    }
    out.people.push_back(std::move(xyc));
    out.person_ids.push_back(id);
  }
  return out;
}

namespace {

const KeypointLayout* layout_for_count(std::size_t points, const std::vector<float>& samples) {
  switch (points) {
    case 17: return find_keypoint_layout("coco17");
    case 18: return find_keypoint_layout("coco18");
    case 19: return find_keypoint_layout("panoptic19");
    case 25: return guess_25_point_layout(samples);
    case 33: return find_keypoint_layout("mediapipe33");
    default: return nullptr;
  }
}

}  // namespace

Result<KeypointSequence> read_openpose(const std::filesystem::path& path, const KeypointReadOptions& options) {
  std::vector<std::filesystem::path> files;
  std::error_code ec;
  if (std::filesystem::is_directory(path, ec)) {
    for (const auto& e : std::filesystem::directory_iterator(path, ec))
      if (e.is_regular_file() && e.path().extension() == ".json") files.push_back(e.path());
    if (files.empty()) return Status(ErrorCode::kNotFound, path.string() + ": no .json files in this folder");
  } else if (std::filesystem::exists(path, ec)) {
    files.push_back(path);
  } else {
    return Status(ErrorCode::kNotFound, path.string() + ": no such file or folder");
  }
  struct Item { std::int64_t frame; std::string name; OpenPoseFrame data; };
  std::vector<Item> items;
  for (const auto& f : files) {
    Result<std::string> bytes = read_file_bytes(f, 64u << 20);
    if (!bytes) return bytes.status();
    Result<OpenPoseFrame> frame = parse_openpose_frame(*bytes, f.string());
    if (!frame) return frame.status();
    items.push_back({frame_number_from_name(f.stem().string()), f.filename().string(), std::move(*frame)});
  }
  std::sort(items.begin(), items.end(), [](const Item& a, const Item& b) {
    return a.frame != b.frame ? a.frame < b.frame : a.name < b.name;
  });
  for (std::size_t i = 1; i < items.size(); ++i)
    if (items[i].frame == items[i - 1].frame)
      return parse_error(path.string() + ": files " + items[i - 1].name + " and " + items[i].name + " have the same frame number");

  // Layout: stated, or from the number of points (BODY_25 vs BODY_25B told apart by geometry).
  std::size_t points = 0;
  std::vector<float> samples;
  for (const Item& it : items)
    for (const auto& p : it.data.people) {
      if (points == 0) points = p.size() / 3;
      if (p.size() / 3 != points)
        return parse_error(path.string() + ": " + it.name + ": a person has " + std::to_string(p.size() / 3) +
                           " keypoints, earlier files have " + std::to_string(points));
      if (points == 25 && samples.size() < 25 * 3 * 200) samples.insert(samples.end(), p.begin(), p.end());
    }
  const KeypointLayout* layout = nullptr;
  if (options.layout == "auto") {
    layout = layout_for_count(points, samples);
    if (!layout && points != 0)
      return Status(ErrorCode::kUnsupported, path.string() + ": " + std::to_string(points) +
                                                 " keypoints per person matches no known layout; name one");
  } else {
    layout = find_keypoint_layout(options.layout);
    if (!layout) return invalid_argument("unknown keypoint layout '" + options.layout + "'");
    if (points != 0 && points != static_cast<std::size_t>(layout->point_count))
      return parse_error(path.string() + ": layout " + options.layout + " has " + std::to_string(layout->point_count) +
                         " points, the files have " + std::to_string(points));
  }

  KeypointSequence seq;
  seq.source.path = path.string();
  seq.source.format = "openpose-json";
  seq.source.units = "px";
  seq.layout = layout ? std::string(layout->name) : "none";
  seq.rate_hz = options.rate_hz;
  seq.frame_index.reserve(items.size());
  seq.keypoints.assign(items.size() * kJointCount, Keypoint2{});
  seq.person_count.reserve(items.size());
  int frames_without_people = 0;
  for (std::size_t r = 0; r < items.size(); ++r) {
    const Item& it = items[r];
    seq.frame_index.push_back(it.frame >= 0 ? it.frame : static_cast<std::int64_t>(r));
    seq.person_count.push_back(static_cast<std::uint8_t>(std::min<std::size_t>(it.data.people.size(), 255)));
    if (it.data.people.empty() || !layout) { ++frames_without_people; continue; }
    double best = -1;
    std::array<Keypoint2, kJointCount> chosen{};
    for (const auto& p : it.data.people) {
      std::array<Keypoint2, kJointCount> mapped;
      double score = 0;
      for (int j = 0; j < kJointCount; ++j) {
        mapped[static_cast<std::size_t>(j)] = map_keypoint(*layout, p.data(), joint_at(j));
        score += mapped[static_cast<std::size_t>(j)].confidence;
      }
      if (score > best) { best = score; chosen = mapped; }
    }
    std::copy(chosen.begin(), chosen.end(), seq.keypoints.begin() + static_cast<long>(r * kJointCount));
  }
  if (frames_without_people > 0)
    seq.source.warnings.push_back(std::to_string(frames_without_people) + " of " + std::to_string(items.size()) +
                                  " frames have no person");
  seq.source.notes = "layout " + seq.layout + (options.layout == "auto" ? " (detected)" : "");
  return seq;
}

std::string write_openpose_frame(std::span<const std::array<Keypoint2, kJointCount>> people) {
  const KeypointLayout& layout = *find_keypoint_layout("body25");
  constexpr int kMidHip = 8;
  std::string out = "{\"version\":1.3,\"people\":[";
  char b[96];
  for (std::size_t p = 0; p < people.size(); ++p) {
    std::vector<Keypoint2> points(static_cast<std::size_t>(layout.point_count));
    for (int j = 0; j < kJointCount; ++j) points[static_cast<std::size_t>(layout.sources[static_cast<std::size_t>(j)][0])] = people[p][static_cast<std::size_t>(j)];
    const Keypoint2& r = people[p][static_cast<std::size_t>(index(Joint::kRHip))];
    const Keypoint2& l = people[p][static_cast<std::size_t>(index(Joint::kLHip))];
    if (r.confidence > 0 && l.confidence > 0)
      points[kMidHip] = {0.5f * (r.x_px + l.x_px), 0.5f * (r.y_px + l.y_px), std::min(r.confidence, l.confidence)};
    out += p ? ",{" : "{";
    out += "\"person_id\":[-1],\"pose_keypoints_2d\":[";
    for (std::size_t i = 0; i < points.size(); ++i) {
      const Keypoint2& k = points[i];
      const bool seen = k.confidence > 0;
      std::snprintf(b, sizeof b, "%s%.3f,%.3f,%.4f", i ? "," : "", seen ? k.x_px : 0.0f, seen ? k.y_px : 0.0f, seen ? k.confidence : 0.0f);
      out += b;
    }
    out += "],\"face_keypoints_2d\":[],\"hand_left_keypoints_2d\":[],\"hand_right_keypoints_2d\":[]}";
  }
  out += "]}\n";
  return out;
}

}  // namespace mvalign
