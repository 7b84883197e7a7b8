#include "sim/render/renderer.hpp"

#include <algorithm>
#include <opencv2/imgproc.hpp>
#include <vector>

#include "sim/render/body_capsules.hpp"

namespace mvalign::sim {

using Eigen::Vector2d;
using Eigen::Vector3d;

namespace {

// Colours (BGR): skin, shirt (right side a shade lighter), trousers.
const cv::Scalar kSkin(120, 150, 205), kShirtLeft(150, 95, 50), kShirtRight(175, 115, 65), kTrousersLeft(60, 55, 50),
    kTrousersRight(80, 75, 70);

cv::Scalar colour_of(const Capsule& c) {
  if (c.from == Joint::kHead || c.to == Joint::kHead) return kSkin;
  const bool leg = c.from == Joint::kLHip || c.from == Joint::kRHip || c.from == Joint::kLKnee || c.from == Joint::kRKnee;
  const bool forearm = c.from == Joint::kLElbow || c.from == Joint::kRElbow;
  if (forearm) return kSkin;
  const bool right = is_right(c.from) || is_right(c.to);
  if (leg) return right ? kTrousersRight : kTrousersLeft;
  return right ? kShirtRight : kShirtLeft;
}

cv::Scalar scaled(const cv::Scalar& c, double f) {
  return cv::Scalar(std::min(255.0, c[0] * f), std::min(255.0, c[1] * f), std::min(255.0, c[2] * f));
}

cv::Point to_point(const Vector2d& p) { return cv::Point(static_cast<int>(std::lround(p.x() * 16)), static_cast<int>(std::lround(p.y() * 16))); }

}  // namespace

Renderer::Renderer(int width_px, int height_px) : width_(width_px), height_(height_px) {
  // A backdrop: a wall darkening towards the top.
  backdrop_.create(height_, width_, CV_8UC3);
  for (int y = 0; y < height_; ++y) {
    const double f = 0.55 + 0.35 * y / std::max(1, height_ - 1);
    backdrop_.row(y).setTo(cv::Scalar(200 * f, 205 * f, 210 * f));
  }
}

void Renderer::draw_floor(const CameraCalibration& cam, cv::Mat& img) const {
  // Floor lines every 0.5 m over +-5 m, drawn in short pieces (the lens bends them).
  const cv::Scalar line(150, 160, 165);
  for (int axis = 0; axis < 2; ++axis) {
    for (int k = -10; k <= 10; ++k) {
      std::vector<cv::Point> pts;
      for (int s = -20; s <= 20; ++s) {
        const Vector3d p = axis == 0 ? Vector3d(0.5 * k, 0.25 * s, 0) : Vector3d(0.25 * s, 0.5 * k, 0);
        Vector2d px;
        if ((cam.cam_from_world * p).z() > 0.3 && project(cam, p, &px) && px.cwiseAbs().maxCoeff() < 4 * std::max(width_, height_))
          pts.push_back(to_point(px));
      }
      if (pts.size() >= 2) cv::polylines(img, pts, false, line, 1, cv::LINE_8, 4);
    }
  }
}

void Renderer::render(const std::array<Vector3d, kJointCount>& joints, double stature_m, const CameraCalibration& cam, cv::Mat* bgr) {
  if (bgr->rows != height_ || bgr->cols != width_ || bgr->type() != CV_8UC3) bgr->create(height_, width_, CV_8UC3);
  backdrop_.copyTo(*bgr);
  draw_floor(cam, *bgr);
  std::vector<Capsule> capsules = body_capsules(joints, stature_m);
  // Painter's algorithm: far capsules first.
  std::vector<std::pair<double, std::size_t>> order;
  for (std::size_t i = 0; i < capsules.size(); ++i) order.emplace_back(-(cam.cam_from_world * (0.5 * (capsules[i].a + capsules[i].b))).z(), i);
  std::sort(order.begin(), order.end());
  const Vector2d light(-0.35, -0.45);  // highlight towards the upper left
  for (const auto& [neg_depth, i] : order) {
    const Capsule& c = capsules[i];
    const double depth = -neg_depth;
    if (depth < 0.2) continue;
    Vector2d pa, pb;
    if (!project(cam, c.a, &pa) || !project(cam, c.b, &pb)) continue;
    const double r_px = c.radius_m * cam.intrinsics.fx_px / depth;
    if (r_px < 0.5 || std::max(pa.cwiseAbs().maxCoeff(), pb.cwiseAbs().maxCoeff()) > 8 * std::max(width_, height_)) continue;
    const cv::Scalar base = colour_of(c);
    const int outline = std::max(2, static_cast<int>(std::lround(2 * r_px + 2)));
    const int body = std::max(1, static_cast<int>(std::lround(2 * r_px)));
    const int shine = std::max(1, static_cast<int>(std::lround(0.8 * r_px)));
    cv::line(*bgr, to_point(pa), to_point(pb), scaled(base, 0.55), outline, cv::LINE_8, 4);
    cv::line(*bgr, to_point(pa), to_point(pb), base, body, cv::LINE_8, 4);
    const Vector2d off = 0.35 * r_px * light;
    cv::line(*bgr, to_point(pa + off), to_point(pb + off), scaled(base, 1.25), shine, cv::LINE_8, 4);
  }
}

}  // namespace mvalign::sim
