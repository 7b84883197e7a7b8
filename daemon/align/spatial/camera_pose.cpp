#include "align/spatial/camera_pose.hpp"

#include "align/spatial/clamped_cost.hpp"

#include <Eigen/Cholesky>
#include <algorithm>
#include <cmath>
#include <opencv2/calib3d.hpp>
#include <opencv2/core/eigen.hpp>
#include <random>

namespace mvalign {
namespace {

constexpr double kDeg = M_PI / 180.0;

struct State {
  Eigen::Matrix3d R;   // cam_from_world rotation
  Eigen::Vector3d c;   // camera centre in world [m]
  double focal_scale = 1;
  double energy = 0;   // sum of weighted clamped distances [px]
};

CameraCalibration to_camera(const State& s, const Intrinsics& base) {
  CameraCalibration cam;
  cam.intrinsics = base;
  cam.intrinsics.fx_px *= s.focal_scale;
  cam.intrinsics.fy_px *= s.focal_scale;
  cam.cam_from_world = Rigid3::from_matrix(s.R, -s.R * s.c);
  cam.has_pose = true;
  return cam;
}

double energy(const State& s, const ClampedCost& cost, double clamp) { return cost(s.R, s.c, s.focal_scale, clamp); }

Eigen::Matrix3d small_rotation(const Eigen::Vector3d& w) {
  const double a = w.norm();
  return a < 1e-15 ? Eigen::Matrix3d::Identity() : Eigen::AngleAxisd(a, w / a).toRotationMatrix();
}

// Robust Levenberg-Marquardt on the reprojection error: points beyond `clamp` carry no weight
// (the clamped cost is flat there), the rest a Huber weight.
State refine_lm(State s, const Intrinsics& base, const std::vector<Correspondence>& corr, double clamp, bool focal) {
  const int np = focal ? 7 : 6;
  auto residuals = [&](const State& st, std::vector<double>* r, std::vector<double>* w) {
    const double fx = base.fx_px * st.focal_scale, fy = base.fy_px * st.focal_scale;
    r->assign(2 * corr.size(), 0);
    w->assign(corr.size(), 0);
    for (std::size_t i = 0; i < corr.size(); ++i) {
      const Eigen::Vector3d p = st.R * (corr[i].point_in_world - st.c);
      if (p.z() <= 1e-6) continue;
      Eigen::Vector2d xn = p.head<2>() / p.z();
      if (base.has_distortion()) xn = distort(base.distortion, xn);
      const double rx = fx * xn.x() + base.cx_px - corr[i].pixel.x(), ry = fy * xn.y() + base.cy_px - corr[i].pixel.y();
      (*r)[2 * i] = rx;
      (*r)[2 * i + 1] = ry;
      const double d = std::sqrt(rx * rx + ry * ry);
      const double huber = clamp / 10;
      (*w)[i] = d >= clamp ? 0 : corr[i].weight * (d <= huber ? 1.0 : huber / d);
    }
  };
  auto perturbed = [&](const State& st, const Eigen::VectorXd& delta) {
    State out = st;
    out.R = small_rotation(delta.head<3>()) * st.R;
    out.c = st.c + delta.segment<3>(3);
    if (focal) out.focal_scale = st.focal_scale * std::exp(delta[6]);
    return out;
  };
  double lambda = 1e-3;
  std::vector<double> r, w, r2, w2;
  bool converged = false;
  for (int it = 0; it < 30 && !converged; ++it) {
    residuals(s, &r, &w);
    double cost = 0;
    for (std::size_t i = 0; i < corr.size(); ++i) cost += w[i] * (r[2 * i] * r[2 * i] + r[2 * i + 1] * r[2 * i + 1]);
    // Numerical Jacobian by central differences.
    Eigen::MatrixXd J(2 * static_cast<Eigen::Index>(corr.size()), np);
    for (int k = 0; k < np; ++k) {
      Eigen::VectorXd d = Eigen::VectorXd::Zero(np);
      d[k] = 1e-6;  // [rad], [m], log focal
      std::vector<double> rp, rm, wp, wm;
      residuals(perturbed(s, d), &rp, &wp);
      residuals(perturbed(s, -d), &rm, &wm);
      for (std::size_t i = 0; i < rp.size(); ++i) J(static_cast<Eigen::Index>(i), k) = (rp[i] - rm[i]) / (2 * d[k]);
    }
    Eigen::MatrixXd H = Eigen::MatrixXd::Zero(np, np);
    Eigen::VectorXd g = Eigen::VectorXd::Zero(np);
    for (std::size_t i = 0; i < corr.size(); ++i) {
      if (w[i] == 0) continue;
      for (int a = 0; a < 2; ++a) {
        const auto row = static_cast<Eigen::Index>(2 * i + static_cast<std::size_t>(a));
        H += w[i] * J.row(row).transpose() * J.row(row);
        g += w[i] * J.row(row).transpose() * r[2 * i + static_cast<std::size_t>(a)];
      }
    }
    bool improved = false;
    for (int tries = 0; tries < 10 && !improved; ++tries) {
      Eigen::MatrixXd Hd = H;
      Hd.diagonal() *= (1 + lambda);
      const Eigen::VectorXd step = -Hd.ldlt().solve(g);
      if (!step.allFinite()) break;
      const State cand = perturbed(s, step);
      residuals(cand, &r2, &w2);
      double c2 = 0;
      for (std::size_t i = 0; i < corr.size(); ++i) c2 += w[i] * (r2[2 * i] * r2[2 * i] + r2[2 * i + 1] * r2[2 * i + 1]);
      if (c2 < cost) {
        s = cand;
        lambda = std::max(lambda / 10, 1e-9);
        improved = true;
        converged = cost - c2 < 1e-10 * cost;
      } else {
        lambda *= 10;
      }
    }
    if (!improved) break;
  }
  return s;
}

}  // namespace

Status McmcCameraOptions::check() const {
  if (!(clamp_px > 0)) return invalid_argument("clamp_px must be > 0");
  if (!(temperature_px > 0)) return invalid_argument("temperature_px must be > 0");
  if (!(start_temperature_px >= 0)) return invalid_argument("start_temperature_px must be >= 0");
  if (!(location_sd_m > 0) || !(rotation_sd_deg > 0)) return invalid_argument("diffusion sizes must be > 0");
  if (!(location_move_probability >= 0 && location_move_probability <= 1)) return invalid_argument("location_move_probability must be in [0, 1]");
  if (chains < 1 || iterations < 10) return invalid_argument("MCMC needs at least 1 chain of 10 iterations");
  if (screening_iterations < 1) return invalid_argument("screening_iterations must be >= 1");
  return Status::ok();
}

double mean_clamped_distance(const CameraCalibration& camera, const std::vector<Correspondence>& c, double clamp_px) {
  if (c.empty()) return 0;
  double s = 0;
  for (const Correspondence& k : c) {
    Eigen::Vector2d px;
    s += project(camera, k.point_in_world, &px) ? std::min((px - k.pixel).norm(), clamp_px) : clamp_px;
  }
  return s / static_cast<double>(c.size());
}

Status CameraStartOptions::check() const {
  if (distances_m.empty() || azimuths < 1) return invalid_argument("camera starts need at least one distance and one azimuth");
  for (double d : distances_m)
    if (!(d > 0)) return invalid_argument("camera start distances must be > 0 m");
  if (!(head_share > 0 && head_share <= 3)) return invalid_argument("camera start head_share must be in (0, 3]");
  return Status::ok();
}

std::vector<Rigid3> camera_starts(const std::vector<Correspondence>& c, const CameraStartOptions& o, double head_height_m) {
  return poses_around(c, o.distances_m, o.azimuths, o.head_share * head_height_m);
}

std::vector<Rigid3> poses_around(const std::vector<Correspondence>& c, const std::vector<double>& distances_m, int azimuths,
                                 double height_m) {
  Eigen::Vector3d centroid = Eigen::Vector3d::Zero();
  for (const Correspondence& k : c) centroid += k.point_in_world;
  if (!c.empty()) centroid /= static_cast<double>(c.size());
  std::vector<Rigid3> out;
  for (double d : distances_m)
    for (int a = 0; a < azimuths; ++a) {
      const double az = 2 * M_PI * a / azimuths;
      const Eigen::Vector3d centre = centroid + Eigen::Vector3d(d * std::cos(az), d * std::sin(az), 0) +
                                     Eigen::Vector3d(0, 0, height_m - centroid.z());
      const Eigen::Vector3d z = (centroid - centre).normalized();               // optical axis
      const Eigen::Vector3d x = z.cross(Eigen::Vector3d::UnitZ()).normalized();  // image right
      const Eigen::Vector3d y = z.cross(x);                                      // image down
      Eigen::Matrix3d R;
      R.row(0) = x;
      R.row(1) = y;
      R.row(2) = z;
      out.push_back(Rigid3::from_matrix(R, -R * centre));
    }
  return out;
}

namespace {

// Annealed Metropolis-Hastings chains over one set of correspondences, sharing one random stream
// (chains run one after another, so the stream's order is fixed by the seed).
struct ChainRunner {
  const std::vector<Correspondence>& corr;
  const ClampedCost& cost;
  const McmcCameraOptions& o;
  Eigen::Vector3d pbar = Eigen::Vector3d::Zero();  // centroid of the points (eq. 3)
  double total_weight = 0;
  std::mt19937_64 rng;
  std::normal_distribution<double> gauss{0, 1};
  std::uniform_real_distribution<double> uni{0, 1};
  int accepted = 0, proposals = 0;

  ChainRunner(const std::vector<Correspondence>& c, const ClampedCost& cc, const McmcCameraOptions& options) : corr(c), cost(cc), o(options), rng(options.seed) {
    for (const Correspondence& k : corr) pbar += k.point_in_world;
    pbar /= static_cast<double>(corr.size());
    for (const Correspondence& k : corr) total_weight += k.weight;
  }

  State propose(const State& s, double T, double t0) {
    State prop = s;
    const double u = uni(rng);
    if (o.estimate_focal && u < 0.2) {
      prop.focal_scale = s.focal_scale * std::exp(o.focal_sd_fraction * gauss(rng));
    } else if (u < (o.estimate_focal ? 0.2 : 0.0) + o.location_move_probability * (o.estimate_focal ? 0.8 : 1.0)) {
      // Location diffusion; its size anneals with the temperature so late moves stay local.
      const double scale = o.location_sd_m * std::sqrt(T / t0) + 0.01 * o.location_sd_m;
      prop.c = s.c + scale * Eigen::Vector3d(gauss(rng), gauss(rng), gauss(rng));
    } else {
      // Rotation diffusion in the camera frame with the compensating location of eq. 3.
      const double sd = o.rotation_sd_deg * kDeg;
      const Eigen::Matrix3d S = small_rotation(sd * Eigen::Vector3d(gauss(rng), gauss(rng), gauss(rng))) * s.R;
      prop.c = (Eigen::Matrix3d::Identity() - S.transpose() * s.R) * pbar + S.transpose() * s.R * s.c;
      prop.R = S;
    }
    prop.energy = energy(prop, cost, o.clamp_px);
    return prop;
  }

  // One run from `s` for `iterations`, from temperature t0 down to the final one over its first
  // half; returns the best state seen and, optionally, the samples of its second half.
  State run(State s, int iterations, std::vector<State>* samples) {
    const int burn = iterations / 2;
    const double t0 = o.start_temperature_px > 0 ? o.start_temperature_px : std::max(3.0 * s.energy / total_weight, o.temperature_px);
    State chain_best = s;
    for (int it = 0; it < iterations; ++it) {
      const double frac = std::min(1.0, static_cast<double>(it) / std::max(burn, 1));
      const double T = t0 * std::pow(o.temperature_px / t0, frac);
      const State prop = propose(s, T, t0);
      ++proposals;
      if (prop.energy <= s.energy || uni(rng) < std::exp(-(prop.energy - s.energy) / T)) {
        s = prop;
        ++accepted;
        if (s.energy < chain_best.energy) chain_best = s;
      }
      if (samples && it >= burn) samples->push_back(s);
    }
    return chain_best;
  }
};

// First on everything within the clamp, then on ever fewer points near the fit (3 x the median
// residual of the points kept last time, at least 8 px): systematic outliers such as left/right
// swaps, tens of pixels off, sit inside the 100 px clamp and would bias one pass.
State refine_robust(const State& best, const Intrinsics& intrinsics, const std::vector<Correspondence>& corr, const ClampedCost& cost,
                    const McmcCameraOptions& o) {
  State refined = refine_lm(best, intrinsics, corr, o.clamp_px, o.estimate_focal);
  double cut = o.clamp_px;
  for (int round = 0; round < 3; ++round) {
    std::vector<double> d;
    const CameraCalibration cam = to_camera(refined, intrinsics);
    for (const Correspondence& k : corr) {
      Eigen::Vector2d px;
      const double e = project(cam, k.point_in_world, &px) ? (px - k.pixel).norm() : o.clamp_px;
      if (e < cut) d.push_back(e);
    }
    if (d.size() < 6) break;
    std::nth_element(d.begin(), d.begin() + static_cast<long>(d.size() / 2), d.end());
    cut = std::clamp(3 * d[d.size() / 2], 8.0, o.clamp_px);
    refined = refine_lm(refined, intrinsics, corr, cut, o.estimate_focal);
  }
  // Judge on the cost clamped at the final cut: the refinement exists to stop points beyond it
  // (swaps) from pulling, so the wider clamp would prefer the biased sample.
  State out = energy(refined, cost, cut) <= energy(best, cost, cut) ? refined : best;
  out.energy = energy(out, cost, o.clamp_px);
  return out;
}

// Posterior spread of the winning chain's samples around the estimate.
void posterior_spread(const std::vector<State>& samples, const State& best, CameraPoseEstimate* out) {
  if (samples.empty()) return;
  double rot2 = 0, pos2 = 0;
  const Eigen::Quaterniond qb(best.R);
  for (const State& s : samples) {
    rot2 += std::pow(rotation_error_deg(Eigen::Quaterniond(s.R), qb), 2);
    pos2 += (s.c - best.c).squaredNorm() / 3.0;
  }
  out->rotation_sd_deg = std::sqrt(rot2 / static_cast<double>(samples.size()));
  out->position_sd_m = std::sqrt(pos2 / static_cast<double>(samples.size()));
}

double inlier_fraction(const CameraCalibration& camera, const std::vector<Correspondence>& corr, double within_px) {
  int inliers = 0;
  for (const Correspondence& k : corr) {
    Eigen::Vector2d px;
    inliers += project(camera, k.point_in_world, &px) && (px - k.pixel).norm() < within_px;
  }
  return static_cast<double>(inliers) / static_cast<double>(corr.size());
}

}  // namespace

Result<CameraPoseEstimate> estimate_camera_mcmc(const std::vector<Correspondence>& corr, const Intrinsics& intrinsics,
                                                const std::vector<Rigid3>& starts, const McmcCameraOptions& o) {
  MVALIGN_RETURN_IF_ERROR(o.check());
  if (corr.size() < 6) return Status(ErrorCode::kFailedPrecondition, "camera pose needs at least 6 correspondences, got " + std::to_string(corr.size()));
  if (starts.empty()) return invalid_argument("camera pose MCMC needs at least one starting pose");
  if (!(intrinsics.fx_px > 0 && intrinsics.fy_px > 0)) return invalid_argument("camera pose needs a positive focal length");
  const ClampedCost cost(corr, intrinsics);
  ChainRunner chains(corr, cost, o);
  // Screen every start briefly; run the most promising ones in full.
  std::vector<State> candidates;
  for (const Rigid3& start : starts) {
    State s;
    s.R = start.rotation.toRotationMatrix();
    s.c = start.inverse().translation;
    s.energy = energy(s, cost, o.clamp_px);
    candidates.push_back(static_cast<int>(starts.size()) > o.chains ? chains.run(s, o.screening_iterations, nullptr) : s);
  }
  std::sort(candidates.begin(), candidates.end(), [](const State& x, const State& y) { return x.energy < y.energy; });
  State best;
  best.energy = std::numeric_limits<double>::infinity();
  std::vector<State> final_samples;
  for (int ch = 0; ch < o.chains; ++ch) {
    std::vector<State> samples;
    const State chain_best = chains.run(candidates[static_cast<std::size_t>(ch) % candidates.size()], o.iterations, &samples);
    if (chain_best.energy < best.energy) {
      best = chain_best;
      final_samples = std::move(samples);
    }
  }
  if (o.refine) best = refine_robust(best, intrinsics, corr, cost, o);
  CameraPoseEstimate out;
  out.accepted = chains.accepted;
  out.proposals = chains.proposals;
  posterior_spread(final_samples, best, &out);
  out.camera = to_camera(best, intrinsics);
  out.mean_distance_px = mean_clamped_distance(out.camera, corr, o.clamp_px);
  out.inlier_fraction = inlier_fraction(out.camera, corr, o.clamp_px / 4);
  return out;
}

Result<CameraCalibration> estimate_camera_pnp(const std::vector<Correspondence>& corr, const Intrinsics& intr, PnpMethod method) {
  if (corr.size() < 6) return Status(ErrorCode::kFailedPrecondition, "PnP needs at least 6 correspondences");
  std::vector<cv::Point3d> obj;
  std::vector<cv::Point2d> img;
  for (const Correspondence& k : corr) {
    obj.emplace_back(k.point_in_world.x(), k.point_in_world.y(), k.point_in_world.z());
    img.emplace_back(k.pixel.x(), k.pixel.y());
  }
  cv::Mat K, D(1, 5, CV_64F);
  cv::eigen2cv(intr.K(), K);
  for (int i = 0; i < 5; ++i) D.at<double>(0, i) = intr.distortion[static_cast<std::size_t>(i)];
  cv::Mat rvec, tvec;
  bool ok = false;
  try {
    if (method == PnpMethod::kRansac)
      ok = cv::solvePnPRansac(obj, img, K, D, rvec, tvec, false, 1000, 8.0, 0.99, cv::noArray(), cv::SOLVEPNP_EPNP);
    else
      ok = cv::solvePnP(obj, img, K, D, rvec, tvec, false, method == PnpMethod::kEpnp ? cv::SOLVEPNP_EPNP : cv::SOLVEPNP_SQPNP);
  } catch (const cv::Exception& e) {
    return Status(ErrorCode::kFailedPrecondition, std::string("OpenCV PnP failed: ") + e.what());
  }
  if (!ok) return Status(ErrorCode::kFailedPrecondition, "OpenCV PnP found no pose");
  cv::Mat Rcv;
  cv::Rodrigues(rvec, Rcv);
  Eigen::Matrix3d R;
  Eigen::Vector3d t;
  cv::cv2eigen(Rcv, R);
  cv::cv2eigen(tvec, t);
  CameraCalibration cam;
  cam.intrinsics = intr;
  cam.cam_from_world = Rigid3::from_matrix(R, t);
  cam.has_pose = true;
  return cam;
}

double rotation_error_deg(const Eigen::Quaterniond& a, const Eigen::Quaterniond& b) {
  return a.angularDistance(b) / kDeg;
}

}  // namespace mvalign
