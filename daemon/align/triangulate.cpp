#include "align/triangulate.hpp"

#include <Eigen/SVD>

namespace mvalign {

bool triangulate_dlt(std::span<const Observation2> observations, Eigen::Vector3d* point_in_world) {
  if (observations.size() < 2) return false;
  Eigen::MatrixXd A(2 * observations.size(), 4);
  for (std::size_t i = 0; i < observations.size(); ++i) {
    const Observation2& o = observations[i];
    const Eigen::Vector2d xn = undistort_to_normalised(o.camera->intrinsics, o.pixel);
    Eigen::Matrix<double, 3, 4> P;
    P.leftCols<3>() = o.camera->cam_from_world.rotation.toRotationMatrix();
    P.col(3) = o.camera->cam_from_world.translation;
    const auto r = static_cast<Eigen::Index>(2 * i);
    A.row(r) = o.weight * (xn.x() * P.row(2) - P.row(0));
    A.row(r + 1) = o.weight * (xn.y() * P.row(2) - P.row(1));
  }
  const Eigen::JacobiSVD<Eigen::MatrixXd> svd(A, Eigen::ComputeFullV);
  const Eigen::Vector4d X = svd.matrixV().col(3);
  if (std::abs(X.w()) < 1e-12) return false;
  *point_in_world = X.head<3>() / X.w();
  return true;
}

}  // namespace mvalign

#include <algorithm>
#include <map>

namespace mvalign {
namespace {

double reprojection_px(const Observation2& o, const Eigen::Vector3d& X) {
  Eigen::Vector2d px;
  if (!project(*o.camera, X, &px)) return 1e9;
  return (px - o.pixel).norm();
}

// DLT on every view, then without the worst one while it is beyond the bound and two remain.
bool triangulate_robust(std::vector<Observation2> obs, double max_px, Eigen::Vector3d* X) {
  while (obs.size() >= 2) {
    if (!triangulate_dlt(obs, X)) return false;
    std::size_t worst = 0;
    double worst_px = -1;
    for (std::size_t i = 0; i < obs.size(); ++i)
      if (const double e = reprojection_px(obs[i], *X); e > worst_px) worst_px = e, worst = i;
    if (worst_px <= max_px) return true;
    if (obs.size() == 2) return false;
    obs.erase(obs.begin() + static_cast<long>(worst));
  }
  return false;
}

}  // namespace

Status TriangulateOptions::check() const {
  if (!(min_confidence >= 0 && min_confidence <= 1)) return invalid_argument("triangulate: min_confidence must be in [0, 1]");
  if (!(max_reprojection_px > 0)) return invalid_argument("triangulate: max_reprojection_px must be > 0");
  return Status::ok();
}

Result<MocapSequence> triangulate_views(const std::vector<const KeypointSequence*>& views, const std::vector<const CameraCalibration*>& cameras,
                                        double rate_hz, const TriangulateOptions& o) {
  MVALIGN_RETURN_IF_ERROR(o.check());
  if (views.size() < 2 || views.size() != cameras.size()) return invalid_argument("triangulation needs two or more views, each with its camera");
  if (!(rate_hz > 0)) return invalid_argument("triangulation needs the video frame rate");
  std::vector<std::map<std::int64_t, int>> row_of(views.size());
  std::int64_t last = -1;
  for (std::size_t v = 0; v < views.size(); ++v)
    for (int r = 0; r < views[v]->frame_count(); ++r) {
      const std::int64_t f = views[v]->frame_index[static_cast<std::size_t>(r)];
      if (f < 0) return invalid_argument("view " + std::to_string(v + 1) + " has a negative frame number");
      row_of[v][f] = r;
      last = std::max(last, f);
    }
  if (last < 0) return invalid_argument("the views have no frames");
  MocapSequence m;
  m.rate_hz = rate_hz;
  m.resize(static_cast<int>(last + 1));
  m.source.format = "triangulated";
  int placed = 0;
  for (int f = 0; f <= last; ++f)
    for (int j = 0; j < kJointCount; ++j) {
      std::vector<Observation2> obs;
      for (std::size_t v = 0; v < views.size(); ++v) {
        const auto it = row_of[v].find(f);
        if (it == row_of[v].end()) continue;
        const Keypoint2& k = views[v]->keypoints[KeypointSequence::at(it->second, joint_at(j))];
        if (k.confidence > 0 && k.confidence >= o.min_confidence) obs.push_back({cameras[v], {k.x_px, k.y_px}, k.confidence});
      }
      Eigen::Vector3d X;
      if (!triangulate_robust(std::move(obs), o.max_reprojection_px, &X)) continue;
      m.joint_in_world_m[MocapSequence::at(f, joint_at(j))] = X;
      m.valid[MocapSequence::at(f, joint_at(j))] = 1;
      ++placed;
    }
  if (placed == 0) return Status(ErrorCode::kFailedPrecondition, "no joint is seen by two views that agree: are the cameras those of these views?");
  return m;
}

}  // namespace mvalign
