// Camera pose from 2D-3D joint correspondences (paper section 3.3).
//
// Metropolis-Hastings on the Gibbs likelihood exp(-sum_i D_i / T), D the pixel distance clamped
// at `clamp_px`, with the paper's two moves: location diffusion N(0, sigma^2 I), and rotation
// diffusion whose location compensation d = (I - S'R) pbar + S'R c (eq. 3) keeps the camera-centred
// points in place. Beyond the paper: several chains started around the subject, annealing from a
// warm temperature, optional focal length, a final robust Levenberg-Marquardt refinement, and the
// posterior spread of rotation and position as the uncertainty. PnP baselines (EPnP, SQPnP,
// RANSAC) from OpenCV for comparison.
#pragma once

#include <cstdint>
#include <vector>

#include "core/camera.hpp"
#include "core/status.hpp"

namespace mvalign {

struct Correspondence {
  Eigen::Vector3d point_in_world = Eigen::Vector3d::Zero();  // [m]
  Eigen::Vector2d pixel = Eigen::Vector2d::Zero();  // detected, distorted [px]
  double weight = 1;                // e.g. detection confidence
};

struct McmcCameraOptions {
  double clamp_px = 100;            // D_i = min(|p_i - proj(P_i)|, clamp) (paper: 100 px)
  double temperature_px = 1.0;      // final temperature of the Gibbs likelihood [px]
  double start_temperature_px = 0;  // 0: 3 x the mean clamped distance at the start
  double location_sd_m = 0.5;       // location diffusion (paper: 500 mm)
  double rotation_sd_deg = 1.0;     // azimuth/elevation/roll diffusion (paper: 1 degree)
  double location_move_probability = 0.5;
  int chains = 4;                   // chains run in full, from the best-screened starts
  int iterations = 3000;            // per chain; the first half anneals
  int screening_iterations = 250;   // every start first runs this long; the best `chains` go on
  bool estimate_focal = false;      // focal length as an unknown (unknown cameras)
  double focal_sd_fraction = 0.02;  // multiplicative focal diffusion
  bool refine = true;               // robust LM refinement of the best sample
  std::uint32_t seed = 1;
  Status check() const;
};

struct CameraPoseEstimate {
  CameraCalibration camera;         // intrinsics (focal updated when estimated) and cam_from_world
  double mean_distance_px = 0;      // mean clamped distance at the estimate
  double inlier_fraction = 0;       // share of correspondences within clamp_px / 4
  double rotation_sd_deg = 0;       // posterior spread over the final chain samples
  double position_sd_m = 0;
  int accepted = 0, proposals = 0;
};

// Mean clamped distance [px] of the correspondences under a camera.
double mean_clamped_distance(const CameraCalibration& camera, const std::vector<Correspondence>& c, double clamp_px);

// Upright cameras on a ring around the points, looking at their centroid: starting states when
// the viewpoint is unknown. `distances_m` are camera-to-centroid distances to try.
std::vector<Rigid3> poses_around(const std::vector<Correspondence>& c, const std::vector<double>& distances_m,
                                 int azimuths, double height_m);

// Where a camera search starts when the viewpoint is unknown (an alignment's first camera, a
// relocalisation): poses_around at these distances, `azimuths` a ring, at head_share of the
// performer's head height (a camera on a tripod looks at the body from about chest height).
struct CameraStartOptions {
  std::vector<double> distances_m{2.5, 4.0, 6.0, 9.0};  // camera to the performer [m]
  int azimuths = 8;                 // starts per ring
  double head_share = 0.8;          // camera height / the mocap's mean head height
  Status check() const;
};
std::vector<Rigid3> camera_starts(const std::vector<Correspondence>& c, const CameraStartOptions& options, double head_height_m);

// MCMC from the given starting poses (one chain per start, cycling; at least options.chains).
Result<CameraPoseEstimate> estimate_camera_mcmc(const std::vector<Correspondence>& correspondences,
                                                const Intrinsics& intrinsics, const std::vector<Rigid3>& starts,
                                                const McmcCameraOptions& options = {});

enum class PnpMethod { kEpnp, kSqpnp, kRansac };
// OpenCV's PnP on the same correspondences (weights ignored).
Result<CameraCalibration> estimate_camera_pnp(const std::vector<Correspondence>& correspondences,
                                              const Intrinsics& intrinsics, PnpMethod method);

// Angle between two rotations [deg].
double rotation_error_deg(const Eigen::Quaterniond& a, const Eigen::Quaterniond& b);

}  // namespace mvalign
