#include "formats/keypoints_csv.hpp"

#include <cmath>
#include <cstdio>

#include "core/numeric.hpp"
#include "formats/file_bytes.hpp"
#include "formats/text/delimited.hpp"

namespace mvalign {

Result<KeypointSequence> parse_keypoints_csv(std::string_view text, std::string_view name) {
  const std::string where(name);
  auto fail = [&](std::size_t line, const std::string& what) {
    return Result<KeypointSequence>(parse_error(where + ":" + std::to_string(line) + ": " + what));
  };
  const auto lines = text::split_lines(text);
  KeypointSequence seq;
  seq.source.path = where;
  seq.source.format = "keypoints-csv";
  seq.source.units = "px";
  seq.layout = "canonical";
  std::size_t li = 0;
  for (; li < lines.size() && (lines[li].starts_with("#") || text::trim(lines[li]).empty()); ++li) {
    const std::string_view c = text::trim(lines[li].substr(lines[li].empty() ? 0 : 1));
    if (c.starts_with("rate_hz:")) text::parse_double(c.substr(8), &seq.rate_hz);
  }
  if (li >= lines.size()) return fail(li, "no header row");
  const char sep = text::guess_separator(lines[li]);
  const auto header = text::split_fields(lines[li], sep);
  if (text::trim(header[0]) != "frame") return fail(li + 1, "first column must be 'frame'");
  // column -> (joint, component 0 x / 1 y / 2 c)
  std::vector<std::pair<int, int>> cols(header.size(), {-1, -1});
  int joints_seen = 0;
  for (std::size_t c = 1; c < header.size(); ++c) {
    const std::string_view h = text::trim(header[c]);
    if (h == "person" || h == "time_s") continue;
    const std::size_t us = h.rfind('_');
    const auto j = us == std::string_view::npos ? std::nullopt : joint_from_name(h.substr(0, us));
    const std::string_view comp = us == std::string_view::npos ? "" : h.substr(us + 1);
    const int k = comp == "x" ? 0 : comp == "y" ? 1 : comp == "c" ? 2 : -1;
    if (!j || k < 0) return fail(li + 1, "column '" + std::string(h) + "' is not <joint>_x, _y or _c of a canonical joint");
    cols[c] = {index(*j), k};
    ++joints_seen;
  }
  if (joints_seen == 0) return fail(li + 1, "no joint columns");
  for (++li; li < lines.size(); ++li) {
    if (text::trim(lines[li]).empty()) continue;
    const auto f = text::split_fields(lines[li], sep);
    if (f.size() != header.size()) return fail(li + 1, std::to_string(f.size()) + " fields, header has " + std::to_string(header.size()));
    double frame = 0;
    if (!text::parse_double(f[0], &frame) || !to_integer<std::int64_t>(frame, -1e15, 1e15))
      return fail(li + 1, "frame is not a frame number");
    std::array<float, kJointCount * 3> v;
    v.fill(std::nanf(""));
    for (std::size_t c = 1; c < f.size(); ++c) {
      if (cols[c].first < 0 || text::trim(f[c]).empty()) continue;
      double x = 0;
      if (!text::parse_double(f[c], &x))
        return fail(li + 1, "column '" + std::string(text::trim(header[c])) + "': '" + std::string(f[c]) + "' is not a number");
      v[static_cast<std::size_t>(cols[c].first * 3 + cols[c].second)] = to_float(x);
    }
    seq.frame_index.push_back(*to_integer<std::int64_t>(frame, -1e15, 1e15));
    seq.person_count.push_back(1);
    for (int j = 0; j < kJointCount; ++j) {
      const float* p = v.data() + 3 * j;
      Keypoint2 k;
      const float conf = std::isnan(p[2]) ? 1.0f : p[2];  // no confidence column: detected = 1
      if (std::isfinite(p[0]) && std::isfinite(p[1]) && conf > 0) k = {p[0], p[1], std::min(conf, 1.0f)};
      seq.keypoints.push_back(k);
    }
  }
  return seq;
}

Result<KeypointSequence> read_keypoints_csv(const std::filesystem::path& path) {
  return parse_file(path, parse_keypoints_csv);
}

std::string write_keypoints_csv(const KeypointSequence& seq) {
  std::string out;
  char buf[96];
  if (seq.rate_hz > 0) {
    std::snprintf(buf, sizeof buf, "# rate_hz: %.9g\n", seq.rate_hz);
    out += buf;
  }
  out += "frame";
  for (int j = 0; j < kJointCount; ++j) {
    const std::string n(joint_name(joint_at(j)));
    out += "," + n + "_x," + n + "_y," + n + "_c";
  }
  out += "\n";
  for (int r = 0; r < seq.frame_count(); ++r) {
    out += std::to_string(seq.frame_index[static_cast<std::size_t>(r)]);
    for (int j = 0; j < kJointCount; ++j) {
      const Keypoint2& k = seq.keypoints[KeypointSequence::at(r, joint_at(j))];
      if (k.confidence <= 0) { out += ",,,0"; continue; }
      std::snprintf(buf, sizeof buf, ",%.3f,%.3f,%.4f", k.x_px, k.y_px, k.confidence);
      out += buf;
    }
    out += "\n";
  }
  return out;
}

}  // namespace mvalign
