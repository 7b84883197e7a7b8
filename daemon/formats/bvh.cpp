#include "formats/bvh.hpp"

#include <Eigen/Geometry>
#include <algorithm>
#include <charconv>
#include <cmath>

#include "formats/file_bytes.hpp"
#include "formats/joint_names.hpp"
#include "formats/units.hpp"

namespace mvalign {
namespace {

class Tokens {
 public:
  explicit Tokens(std::string_view s) : s_(s) {}
  bool next(std::string_view* tok) {
    while (pos_ < s_.size() && std::isspace(static_cast<unsigned char>(s_[pos_]))) {
      if (s_[pos_] == '\n') ++line_;
      ++pos_;
    }
    if (pos_ >= s_.size()) return false;
    const std::size_t b = pos_;
    while (pos_ < s_.size() && !std::isspace(static_cast<unsigned char>(s_[pos_]))) ++pos_;
    *tok = s_.substr(b, pos_ - b);
    return true;
  }
  int line() const { return line_; }

 private:
  std::string_view s_;
  std::size_t pos_ = 0;
  int line_ = 1;
};

bool to_double(std::string_view t, double* out) {
  if (!t.empty() && t[0] == '+') t.remove_prefix(1);
  const auto [p, ec] = std::from_chars(t.data(), t.data() + t.size(), *out);
  return ec == std::errc() && p == t.data() + t.size() && std::isfinite(*out);
}

int channel_code(std::string_view c) {
  static constexpr std::string_view kNames[] = {"Xposition", "Yposition", "Zposition",
                                                "Xrotation", "Yrotation", "Zrotation"};
  for (int i = 0; i < 6; ++i)
    if (c == kNames[i]) return i;
  return -1;
}

int find_joint(const BvhFile& bvh, std::string_view name) {
  const std::string n = normalise_joint_name(name);
  for (std::size_t i = 0; i < bvh.joints.size(); ++i)
    if (normalise_joint_name(bvh.joints[i].name) == n) return static_cast<int>(i);
  return -1;
}

Result<std::array<int, kJointCount>> assign(const BvhFile& bvh, const BvhReadOptions& options) {
  return assign_joints_by_name([&](std::string_view n) { return find_joint(bvh, n); }, options.joint_names);
}

}  // namespace

Result<BvhFile> parse_bvh(std::string_view text, std::string_view name) {
  const std::string where(name);
  Tokens tk(text);
  std::string_view t;
  auto fail = [&](const std::string& what) {
    return Result<BvhFile>(parse_error(where + ":" + std::to_string(tk.line()) + ": " + what));
  };
  if (!tk.next(&t) || t != "HIERARCHY") return fail("expected HIERARCHY at the start: not a BVH file");
  BvhFile bvh;
  std::vector<int> stack;      // open joints; -2 marks an End Site
  int pending_parent = -1;
  while (tk.next(&t)) {
    if (t == "ROOT" || t == "JOINT") {
      if ((t == "ROOT") != stack.empty()) return fail(std::string(t) + " in the wrong place");
      if (bvh.joints.size() >= 10000) return fail("more than 10000 joints");
      BvhJoint j;
      if (!tk.next(&t)) return fail("joint without a name");
      j.name = std::string(t);
      j.parent = stack.empty() ? -1 : stack.back();
      if (j.parent == -2) return fail("joint inside an End Site");
      bvh.joints.push_back(std::move(j));
      pending_parent = static_cast<int>(bvh.joints.size()) - 1;
    } else if (t == "End") {
      if (!tk.next(&t) || t != "Site") return fail("expected 'Site' after 'End'");
      if (stack.empty() || stack.back() < 0) return fail("End Site outside a joint");
      pending_parent = -2;
    } else if (t == "{") {
      if (pending_parent == -1) return fail("'{' without a joint");
      stack.push_back(pending_parent);
      pending_parent = -1;
    } else if (t == "}") {
      if (stack.empty()) return fail("unbalanced '}'");
      stack.pop_back();
    } else if (t == "OFFSET") {
      Eigen::Vector3d o;
      for (int i = 0; i < 3; ++i) {
        if (!tk.next(&t) || !to_double(t, &o[i])) return fail("OFFSET needs three numbers");
      }
      if (stack.empty()) return fail("OFFSET outside a joint");
      if (stack.back() == -2) {
        BvhJoint& owner = bvh.joints[static_cast<std::size_t>(stack[stack.size() - 2])];
        owner.end_site = o;
        owner.has_end_site = true;
      } else {
        bvh.joints[static_cast<std::size_t>(stack.back())].offset = o;
      }
    } else if (t == "CHANNELS") {
      double n = 0;
      if (!tk.next(&t) || !to_double(t, &n) || n < 0 || n > 6 || n != std::floor(n))
        return fail("CHANNELS needs a count from 0 to 6");
      if (stack.empty() || stack.back() < 0) return fail("CHANNELS outside a joint");
      BvhJoint& j = bvh.joints[static_cast<std::size_t>(stack.back())];
      j.first_channel = bvh.channel_count;
      for (int i = 0; i < static_cast<int>(n); ++i) {
        if (!tk.next(&t)) return fail("missing channel name");
        const int c = channel_code(t);
        if (c < 0) return fail("unknown channel '" + std::string(t) + "'");
        j.channels.push_back(c);
      }
      bvh.channel_count += static_cast<int>(n);
    } else if (t == "MOTION") {
      break;
    } else {
      return fail("unexpected '" + std::string(t) + "' in HIERARCHY");
    }
  }
  if (bvh.joints.empty()) return fail("no ROOT joint");
  if (!stack.empty()) return fail("HIERARCHY ends with unclosed '{'");
  if (t != "MOTION") return fail("no MOTION section");
  double frames = 0;
  if (!tk.next(&t) || t != "Frames:" || !tk.next(&t) || !to_double(t, &frames) || frames < 0 ||
      frames > 1e8)
    return fail("expected 'Frames: N'");
  if (!tk.next(&t) || t != "Frame" || !tk.next(&t) || t != "Time:" || !tk.next(&t) ||
      !to_double(t, &bvh.frame_time_s) || !(bvh.frame_time_s > 0))
    return fail("expected 'Frame Time: seconds' with a positive value");
  bvh.frame_count = static_cast<int>(frames);
  const std::size_t n = static_cast<std::size_t>(bvh.frame_count) * static_cast<std::size_t>(bvh.channel_count);
  if (n > text.size()) return fail("Frames: " + std::to_string(bvh.frame_count) + " cannot fit in a file this size");
  bvh.motion.resize(n);
  for (std::size_t i = 0; i < n; ++i) {
    if (!tk.next(&t))
      return fail("motion data ends after " + std::to_string(i / static_cast<std::size_t>(std::max(bvh.channel_count, 1))) +
                  " of " + std::to_string(bvh.frame_count) + " frames");
    if (!to_double(t, &bvh.motion[i])) return fail("bad number '" + std::string(t) + "' in motion data");
  }
  return bvh;
}

std::vector<Eigen::Vector3d> bvh_forward_kinematics(const BvhFile& bvh, int frame) {
  const std::size_t n = bvh.joints.size();
  std::vector<Eigen::Matrix3d> world_rot(n);
  std::vector<Eigen::Vector3d> world_pos(n);
  const double* row = bvh.motion.data() + static_cast<std::size_t>(frame) * static_cast<std::size_t>(bvh.channel_count);
  for (std::size_t i = 0; i < n; ++i) {
    const BvhJoint& j = bvh.joints[i];
    Eigen::Vector3d translation = j.offset;
    bool has_position = false;
    Eigen::Matrix3d rot = Eigen::Matrix3d::Identity();
    for (std::size_t c = 0; c < j.channels.size(); ++c) {
      const double v = row[j.first_channel + static_cast<int>(c)];
      const int code = j.channels[c];
      if (code < 3) {
        // Position channels replace the offset (what exporters that key every joint write).
        if (!has_position) translation.setZero();
        has_position = true;
        translation[code] = v;
      } else {
        // Rotations compose in channel order: the first listed is outermost.
        rot = rot * Eigen::AngleAxisd(v * M_PI / 180.0, Eigen::Vector3d::Unit(code - 3)).toRotationMatrix();
      }
    }
    if (j.parent < 0) {
      world_rot[i] = rot;
      world_pos[i] = translation;
    } else {
      const auto p = static_cast<std::size_t>(j.parent);
      world_pos[i] = world_pos[p] + world_rot[p] * translation;
      world_rot[i] = world_rot[p] * rot;
    }
  }
  // End sites ride along as extra points after the joints.
  for (std::size_t i = 0; i < n; ++i)
    if (bvh.joints[i].has_end_site) world_pos.push_back(world_pos[i] + world_rot[i] * bvh.joints[i].end_site);
  return world_pos;
}

std::map<std::string, std::string> bvh_joint_assignment(const BvhFile& bvh, const BvhReadOptions& options) {
  std::map<std::string, std::string> out;
  Result<std::array<int, kJointCount>> idx = assign(bvh, options);
  for (int j = 0; j < kJointCount; ++j) {
    const int k = idx ? (*idx)[static_cast<std::size_t>(j)] : -1;
    out[std::string(joint_name(joint_at(j)))] = k >= 0 ? bvh.joints[static_cast<std::size_t>(k)].name : "";
  }
  return out;
}

Result<MocapSequence> bvh_to_mocap(const BvhFile& bvh, std::string_view name, const BvhReadOptions& options) {
  const std::string where(name);
  if (options.up_axis != "Y" && options.up_axis != "Z")
    return invalid_argument(where + ": up axis '" + options.up_axis + "' must be Y or Z");
  Result<std::array<int, kJointCount>> idx = assign(bvh, options);
  if (!idx) return idx.status().with_context(where);
  if (const std::string missing = missing_joints(*idx); !missing.empty())
    return Status(ErrorCode::kNotFound, where + ": no BVH joint found for " + missing +
                                            " (name them with a joint override, canonical=bvh_name)");

  const bool y_up = options.up_axis == "Y";
  MocapSequence seq;
  seq.source.path = where;
  seq.source.format = "bvh";
  seq.source.up_axis = options.up_axis;
  seq.rate_hz = 1.0 / bvh.frame_time_s;
  seq.resize(bvh.frame_count);
  const auto head_idx = static_cast<std::size_t>((*idx)[static_cast<std::size_t>(index(Joint::kHead))]);
  // The end site of the head is the top of the skull; the head centre lies halfway there.
  int head_end = -1;
  if (bvh.joints[head_idx].has_end_site && bvh.joints[head_idx].end_site.norm() > 0) {
    head_end = static_cast<int>(bvh.joints.size());
    for (std::size_t i = 0; i < head_idx; ++i) head_end += bvh.joints[i].has_end_site ? 1 : 0;
  }
  for (int f = 0; f < bvh.frame_count; ++f) {
    const std::vector<Eigen::Vector3d> world = bvh_forward_kinematics(bvh, f);
    for (int j = 0; j < kJointCount; ++j) {
      Eigen::Vector3d p = world[static_cast<std::size_t>((*idx)[static_cast<std::size_t>(j)])];
      if (joint_at(j) == Joint::kHead && head_end >= 0) p = 0.5 * (p + world[static_cast<std::size_t>(head_end)]);
      seq.joint_in_world_m[MocapSequence::at(f, joint_at(j))] = y_up ? y_up_to_z_up(p) : p;
      seq.valid[MocapSequence::at(f, joint_at(j))] = 1;
    }
  }
  // Units: stated, or guessed from the performer's height in the first frame.
  std::string unit = options.units;
  if (unit == "auto") {
    double stature = 0;
    if (bvh.frame_count > 0) {
      const double top = seq.pos(0, Joint::kHead).z();
      const double foot = std::min(seq.pos(0, Joint::kRAnkle).z(), seq.pos(0, Joint::kLAnkle).z());
      stature = (top - foot) * 1.1;  // head centre to ankle is about 0.9 of standing height
    }
    unit = guess_length_unit(stature);
    seq.source.notes = "units not stated in BVH; '" + unit + "' gives a human height";
  }
  const std::optional<double> scale = metres_per_unit(unit);
  if (!scale) return invalid_argument(where + ": unknown unit '" + unit + "'");
  seq.source.units = unit;
  for (auto& p : seq.joint_in_world_m) p *= *scale;
  return seq;
}

Result<MocapSequence> read_bvh(const std::filesystem::path& path, const BvhReadOptions& options) {
  Result<std::string> text = read_file_bytes(path);
  if (!text) return text.status();
  Result<BvhFile> bvh = parse_bvh(*text, path.string());
  if (!bvh) return bvh.status();
  return bvh_to_mocap(*bvh, path.string(), options);
}

}  // namespace mvalign
