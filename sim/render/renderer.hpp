// Renders what the camera sees: a shaded body (trunk sides, limbs as capsules, a head) in front
// of a studio backdrop with a floor grid, through the frame's camera (lens distortion applied to
// the capsules' centre lines). Real pixels for video pipelines and for a real 2D detector.
#pragma once

#include <array>
#include <opencv2/core.hpp>

#include "core/camera.hpp"
#include "core/joints.hpp"

namespace mvalign::sim {

class Renderer {
 public:
  Renderer(int width_px, int height_px);
  // Draws into *bgr (CV_8UC3, resized as needed).
  void render(const std::array<Eigen::Vector3d, kJointCount>& joint_in_world, double stature_m, const CameraCalibration& camera,
              cv::Mat* bgr);

 private:
  void draw_floor(const CameraCalibration& camera, cv::Mat& img) const;
  int width_, height_;
  cv::Mat backdrop_;
};

}  // namespace mvalign::sim
