#include "formats/joint_table.hpp"

#include <cmath>
#include <cstdio>

#include "formats/file_bytes.hpp"
#include "formats/text/delimited.hpp"

namespace mvalign {

std::string joint_table_csv(const JointTable& t) {
  std::string out = "video_frame,mocap_time_s";
  for (int j = 0; j < kJointCount; ++j) {
    const std::string n(joint_name(joint_at(j)));
    out += "," + n + "_x," + n + "_y";
  }
  out += "\n";
  char b[64];
  for (std::size_t i = 0; i < t.video_frame.size(); ++i) {
    std::snprintf(b, sizeof b, "%lld,%.6f", static_cast<long long>(t.video_frame[i]), t.mocap_time_s[i]);
    out += b;
    for (const Eigen::Vector2d& p : t.joints[i]) {
      if (!p.allFinite()) { out += ",,"; continue; }
      std::snprintf(b, sizeof b, ",%.2f,%.2f", p.x(), p.y());
      out += b;
    }
    out += "\n";
  }
  return out;
}

JointTable joint_table(const KeypointSequence& k, const std::vector<double>& mocap_time_s) {
  JointTable t;
  for (int r = 0; r < k.frame_count(); ++r) {
    t.video_frame.push_back(k.frame_index[static_cast<std::size_t>(r)]);
    t.mocap_time_s.push_back(static_cast<std::size_t>(r) < mocap_time_s.size() ? mocap_time_s[static_cast<std::size_t>(r)] : std::nan(""));
    std::array<Eigen::Vector2d, kJointCount> j;
    for (int q = 0; q < kJointCount; ++q) {
      const Keypoint2& p = k.keypoints[KeypointSequence::at(r, joint_at(q))];
      j[static_cast<std::size_t>(q)] = p.confidence > 0 ? Eigen::Vector2d(p.x_px, p.y_px) : Eigen::Vector2d(std::nan(""), std::nan(""));
    }
    t.joints.push_back(j);
  }
  return t;
}

Result<JointTable> parse_joint_table(std::string_view text, std::string_view name) {
  const std::string where(name);
  const auto lines = text::split_lines(text);
  if (lines.empty()) return parse_error(where + ": empty");
  const auto header = text::split_fields(lines[0], ',');
  if (header.size() < 2 || text::trim(header[0]) != "video_frame" || text::trim(header[1]) != "mocap_time_s")
    return parse_error(where + ":1: expected 'video_frame,mocap_time_s,<joint>_x,<joint>_y,...'");
  std::vector<std::pair<int, int>> cols(header.size(), {-1, -1});
  for (std::size_t c = 2; c < header.size(); ++c) {
    const std::string_view h = text::trim(header[c]);
    const std::size_t us = h.rfind('_');
    const auto j = us == std::string_view::npos ? std::nullopt : joint_from_name(h.substr(0, us));
    const std::string_view comp = us == std::string_view::npos ? "" : h.substr(us + 1);
    if (!j || (comp != "x" && comp != "y")) return parse_error(where + ":1: column '" + std::string(h) + "' is not <joint>_x or _y");
    cols[c] = {index(*j), comp == "x" ? 0 : 1};
  }
  JointTable t;
  for (std::size_t li = 1; li < lines.size(); ++li) {
    if (text::trim(lines[li]).empty()) continue;
    const auto f = text::split_fields(lines[li], ',');
    if (f.size() != header.size()) return parse_error(where + ":" + std::to_string(li + 1) + ": wrong number of fields");
    double frame = 0, time = 0;
    if (!text::parse_double(f[0], &frame) || !text::parse_double(f[1], &time) || !std::isfinite(frame) || std::abs(frame) > 1e12)
      return parse_error(where + ":" + std::to_string(li + 1) + ": video_frame and mocap_time_s must be numbers");
    std::array<Eigen::Vector2d, kJointCount> joints;
    joints.fill(Eigen::Vector2d(std::nan(""), std::nan("")));
    for (std::size_t c = 2; c < f.size(); ++c) {
      double v = std::nan("");
      if (!text::trim(f[c]).empty() && !text::parse_double(f[c], &v))
        return parse_error(where + ":" + std::to_string(li + 1) + ": column " + std::to_string(c + 1) + " is not a number");
      joints[static_cast<std::size_t>(cols[c].first)][cols[c].second] = v;
    }
    t.video_frame.push_back(static_cast<std::int64_t>(frame));
    t.mocap_time_s.push_back(time);
    t.joints.push_back(joints);
  }
  return t;
}

Result<JointTable> read_joint_table(const std::filesystem::path& path) {
  return parse_file(path, parse_joint_table);
}

}  // namespace mvalign
