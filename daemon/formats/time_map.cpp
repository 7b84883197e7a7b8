#include "formats/time_map.hpp"

#include <algorithm>
#include <cmath>
#include <string>

#include "formats/file_bytes.hpp"
#include "formats/text/delimited.hpp"

namespace mvalign {

Result<TimeMap> parse_time_map(std::string_view text, std::string_view name) {
  const std::string where(name);
  const std::vector<std::string_view> lines = text::split_lines(text);
  std::size_t first = 0;
  while (first < lines.size() && (text::trim(lines[first]).empty() || lines[first].front() == '#')) ++first;
  if (first == lines.size()) return Status(ErrorCode::kParse, where + ": empty time map (wants a header with video_frame and mocap_time_s)");
  const char sep = text::guess_separator(lines[first]);
  const std::vector<std::string_view> header = text::split_fields(lines[first], sep);
  int frame_col = -1, time_col = -1;
  for (std::size_t k = 0; k < header.size(); ++k) {
    if (text::trim(header[k]) == "video_frame") frame_col = static_cast<int>(k);
    if (text::trim(header[k]) == "mocap_time_s") time_col = static_cast<int>(k);
  }
  if (frame_col < 0 || time_col < 0)
    return Status(ErrorCode::kParse, where + ":" + std::to_string(first + 1) + ": the header must name video_frame and mocap_time_s");
  TimeMap map;
  for (std::size_t i = first + 1; i < lines.size(); ++i) {
    if (text::trim(lines[i]).empty() || lines[i].front() == '#') continue;
    const std::string at = where + ":" + std::to_string(i + 1);
    const std::vector<std::string_view> f = text::split_fields(lines[i], sep);
    double frame = 0, t = 0;
    if (static_cast<int>(f.size()) <= std::max(frame_col, time_col) || !text::parse_double(f[static_cast<std::size_t>(frame_col)], &frame) ||
        !text::parse_double(f[static_cast<std::size_t>(time_col)], &t))
      return Status(ErrorCode::kParse, at + ": wants a video frame number and a mocap time in seconds");
    if (!(frame >= 0) || frame != std::floor(frame)) return Status(ErrorCode::kParse, at + ": video_frame must be a whole number >= 0");
    if (!std::isfinite(t)) continue;  // a frame without a time (an alignment's frame outside the mocap)
    const auto v = static_cast<std::int64_t>(frame);
    if (!map.video_frame.empty() && v <= map.video_frame.back())
      return Status(ErrorCode::kInvalidArgument, at + ": video frame " + std::to_string(v) + " after frame " + std::to_string(map.video_frame.back()) +
                                                     ": the frames must increase");
    if (!map.mocap_time_s.empty() && t < map.mocap_time_s.back())
      return Status(ErrorCode::kInvalidArgument, at + ": mocap time " + std::to_string(t) + " s at video frame " + std::to_string(v) + " is before " +
                                                     std::to_string(map.mocap_time_s.back()) + " s at frame " + std::to_string(map.video_frame.back()) +
                                                     ": a time map never goes back");
    map.video_frame.push_back(v);
    map.mocap_time_s.push_back(t);
  }
  if (map.video_frame.empty()) return Status(ErrorCode::kParse, where + ": no rows with a mocap time");
  return map;
}

Result<TimeMap> read_time_map(const std::filesystem::path& path) { return parse_file(path, parse_time_map); }

Result<std::vector<double>> times_from_map(const TimeMap& map, const KeypointSequence& kp, std::string_view name) {
  std::vector<double> out(static_cast<std::size_t>(kp.frame_count()));
  std::int64_t first_missing = -1, last_missing = -1;
  int missing = 0;
  for (std::size_t r = 0; r < out.size(); ++r) {
    const std::int64_t v = kp.frame_index[r];
    const auto hi = std::lower_bound(map.video_frame.begin(), map.video_frame.end(), v);
    if (hi == map.video_frame.end() || (*hi != v && hi == map.video_frame.begin())) {
      if (missing++ == 0) first_missing = v;
      last_missing = v;
      continue;
    }
    const auto k = static_cast<std::size_t>(hi - map.video_frame.begin());
    if (*hi == v) {
      out[r] = map.mocap_time_s[k];
      continue;
    }
    const double u = static_cast<double>(v - map.video_frame[k - 1]) / static_cast<double>(*hi - map.video_frame[k - 1]);
    out[r] = (1 - u) * map.mocap_time_s[k - 1] + u * map.mocap_time_s[k];
  }
  if (missing > 0)
    return Status(ErrorCode::kInvalidArgument, std::string(name) + " covers video frames " + std::to_string(map.video_frame.front()) + "-" +
                                                   std::to_string(map.video_frame.back()) + ", not " + std::to_string(missing) +
                                                   " of the keypoints' frames (" + std::to_string(first_missing) + "-" + std::to_string(last_missing) + ")");
  return out;
}

std::vector<double> times_from_sync(const KeypointSequence& kp, double video_rate_hz, double start_s) {
  std::vector<double> out(static_cast<std::size_t>(kp.frame_count()));
  for (std::size_t r = 0; r < out.size(); ++r) out[r] = start_s + static_cast<double>(kp.frame_index[r]) / video_rate_hz;
  return out;
}

}  // namespace mvalign
