// BVH (Biovision hierarchy): any channel order, position channels on any joint, forward
// kinematics to world positions, then canonical joints by joint name (overridable).
//
// BVH states no unit: we take the one that makes the performer's height human (m, cm, mm or
// inches; override with `units`) and say which in SourceInfo. BVH is Y up unless told otherwise.
#pragma once

#include <Eigen/Core>
#include <filesystem>
#include <map>
#include <string>
#include <vector>

#include "core/sequence.hpp"
#include "core/status.hpp"

namespace mvalign {

struct BvhJoint {
  std::string name;
  int parent = -1;
  Eigen::Vector3d offset = Eigen::Vector3d::Zero();
  std::vector<int> channels;      // 0..2 Xpos Ypos Zpos, 3..5 Xrot Yrot Zrot, in file order
  int first_channel = 0;          // column of the first channel in a motion row
  Eigen::Vector3d end_site = Eigen::Vector3d::Zero();  // offset of an End Site child, if any
  bool has_end_site = false;
};

struct BvhFile {
  std::vector<BvhJoint> joints;   // parents before children
  int channel_count = 0;
  double frame_time_s = 0;
  int frame_count = 0;
  std::vector<double> motion;     // [frame * channel_count + channel], degrees and file units
};

struct BvhReadOptions {
  std::string units = "auto";     // "auto", "m", "cm", "mm", "in"
  std::string up_axis = "Y";      // "Y" or "Z"
  std::map<std::string, std::string> joint_names;  // canonical name -> BVH joint name override
};

Result<BvhFile> parse_bvh(std::string_view text, std::string_view name);

// World position of every BVH joint in one frame, in file units and file axes.
std::vector<Eigen::Vector3d> bvh_forward_kinematics(const BvhFile& bvh, int frame);

// Canonical joints [m], Z up.
Result<MocapSequence> bvh_to_mocap(const BvhFile& bvh, std::string_view name,
                                   const BvhReadOptions& options = {});
Result<MocapSequence> read_bvh(const std::filesystem::path& path, const BvhReadOptions& options = {});

// Which BVH joint each canonical joint is read from (after aliases and overrides); "" if none.
std::map<std::string, std::string> bvh_joint_assignment(const BvhFile& bvh,
                                                        const BvhReadOptions& options = {});

}  // namespace mvalign
