#include "core/keypoint_layouts.hpp"

#include <algorithm>
#include <cmath>
#include <vector>

namespace mvalign {
namespace {

using S = std::array<std::int8_t, 2>;
constexpr S one(int i) { return {static_cast<std::int8_t>(i), -1}; }
constexpr S mean(int a, int b) { return {static_cast<std::int8_t>(a), static_cast<std::int8_t>(b)}; }

// Canonical order: r_shoulder r_elbow r_wrist l_shoulder l_elbow l_wrist
//                  r_hip r_knee r_ankle l_hip l_knee l_ankle head neck
constexpr std::array<KeypointLayout, 7> kLayouts = {{
    {"body25", "OpenPose BODY_25", 25,
     {one(2), one(3), one(4), one(5), one(6), one(7), one(9), one(10), one(11), one(12), one(13),
      one(14), one(0), one(1)}},
    {"body25b", "OpenPose BODY_25B (COCO order + upper neck, head top, feet)", 25,
     {one(6), one(8), one(10), one(5), one(7), one(9), one(12), one(14), one(16), one(11),
      one(13), one(15), one(0), mean(5, 6)}},
    {"coco17", "COCO-17 (MMPose, Detectron, YOLO)", 17,
     {one(6), one(8), one(10), one(5), one(7), one(9), one(12), one(14), one(16), one(11),
      one(13), one(15), one(0), mean(5, 6)}},
    {"coco18", "OpenPose COCO-18", 18,
     {one(2), one(3), one(4), one(5), one(6), one(7), one(8), one(9), one(10), one(11), one(12),
      one(13), one(0), one(1)}},
    {"mediapipe33", "MediaPipe / BlazePose 33", 33,
     {one(12), one(14), one(16), one(11), one(13), one(15), one(24), one(26), one(28), one(23),
      one(25), one(27), one(0), mean(11, 12)}},
    {"h36m17", "Human3.6M 17 (head = 'neck/nose' point 9, neck = thorax)", 17,
     {one(14), one(15), one(16), one(11), one(12), one(13), one(1), one(2), one(3), one(4),
      one(5), one(6), one(9), one(8)}},
    {"panoptic19", "CMU Panoptic COCO-19", 19,
     {one(9), one(10), one(11), one(3), one(4), one(5), one(12), one(13), one(14), one(6), one(7),
      one(8), one(1), one(0)}},
}};

}  // namespace

std::span<const KeypointLayout> keypoint_layouts() { return kLayouts; }

const KeypointLayout* find_keypoint_layout(std::string_view name) {
  for (const auto& l : kLayouts)
    if (l.name == name) return &l;
  return nullptr;
}

Keypoint2 map_keypoint(const KeypointLayout& layout, const float* xyc, Joint j) {
  const S& s = layout.sources[static_cast<std::size_t>(index(j))];
  Keypoint2 out{};
  int n = 0;
  float conf = 1;
  for (std::int8_t i : s) {
    if (i < 0) continue;
    const float* p = xyc + 3 * i;
    if (!(p[2] > 0) || !std::isfinite(p[0]) || !std::isfinite(p[1])) return {};
    out.x_px += p[0];
    out.y_px += p[1];
    conf = std::min(conf, p[2]);
    ++n;
  }
  if (n == 0) return {};
  out.x_px /= static_cast<float>(n);
  out.y_px /= static_cast<float>(n);
  out.confidence = std::min(conf, 1.0f);
  return out;
}

bool map_point3(const KeypointLayout& layout, const double* xyzc, Joint j, Eigen::Vector3d* out) {
  const S& s = layout.sources[static_cast<std::size_t>(index(j))];
  Eigen::Vector3d sum = Eigen::Vector3d::Zero();
  int n = 0;
  for (std::int8_t i : s) {
    if (i < 0) continue;
    const double* p = xyzc + 4 * i;
    if (!(p[3] > 0) || !std::isfinite(p[0]) || !std::isfinite(p[1]) || !std::isfinite(p[2]))
      return false;
    sum += Eigen::Vector3d(p[0], p[1], p[2]);
    ++n;
  }
  if (n == 0) return false;
  *out = sum / n;
  return true;
}

const KeypointLayout* guess_25_point_layout(std::span<const float> xyc_frames) {
  constexpr std::size_t kStride = 25 * 3;
  // Two tests, each "is point m the midpoint of points a and b" (relative to |a - b|):
  // BODY_25 has neck 1 = mid(shoulders 2, 5) and mid-hip 8 = mid(hips 9, 12); in BODY_25B those
  // indices are eyes, shoulders, elbows and wrists, which never line up that way.
  constexpr int kTests[2][3] = {{1, 2, 5}, {8, 9, 12}};
  std::vector<double> ratios;
  for (std::size_t f = 0; f + kStride <= xyc_frames.size(); f += kStride) {
    const float* p = xyc_frames.data() + f;
    for (const auto& t : kTests) {
      const float* m = p + 3 * t[0];
      const float* a = p + 3 * t[1];
      const float* b = p + 3 * t[2];
      if (!(m[2] > 0 && a[2] > 0 && b[2] > 0)) continue;
      const double span = std::hypot(a[0] - b[0], a[1] - b[1]);
      if (span < 1e-6) continue;
      ratios.push_back(std::hypot(m[0] - 0.5 * (a[0] + b[0]), m[1] - 0.5 * (a[1] + b[1])) / span);
    }
  }
  if (ratios.empty()) return nullptr;
  std::nth_element(ratios.begin(), ratios.begin() + static_cast<long>(ratios.size() / 2), ratios.end());
  return find_keypoint_layout(ratios[ratios.size() / 2] < 0.25 ? "body25" : "body25b");
}

}  // namespace mvalign
