// Known timing for `mvalign align`: the mocap time of video frames, when a sync box, a timecode
// or another tool has measured it. A time map file is CSV with a header naming `video_frame` and
// `mocap_time_s` (any other columns are ignored, so an alignment.csv or a simulator's truth.csv
// is one); video frames increase, mocap times never decrease.
#pragma once

#include <cstdint>
#include <filesystem>
#include <string_view>
#include <vector>

#include "core/sequence.hpp"
#include "core/status.hpp"

namespace mvalign {

struct TimeMap {
  std::vector<std::int64_t> video_frame;
  std::vector<double> mocap_time_s;
};
Result<TimeMap> parse_time_map(std::string_view text, std::string_view name);
Result<TimeMap> read_time_map(const std::filesystem::path& path);

// The mocap time of every keypoint row: linear between the map's frames; a row outside the map's
// frames is an error naming them (a map is not extrapolated).
Result<std::vector<double>> times_from_map(const TimeMap& map, const KeypointSequence& keypoints, std::string_view name);
// A sync box or shared start: frame i at mocap time start_s + i / video_rate_hz.
std::vector<double> times_from_sync(const KeypointSequence& keypoints, double video_rate_hz, double start_s);

}  // namespace mvalign
