#include "align/clean/keypoint_cleaner.hpp"

#include <array>
#include <cmath>

namespace mvalign {
namespace {

// Position/velocity state of one axis pair with the shared covariance [[p, c], [c, v]].
struct Track {
  bool alive = false;
  double x = 0, y = 0, vx = 0, vy = 0;
  double p = 0, c = 0, v = 0;
  int gap = 0;          // frames since the last accepted measurement
  int rejections = 0;   // consecutive gated-out measurements
};

struct Step {            // filtered state and covariance of one joint in one frame, for RTS
  double xf, yf, vxf, vyf, pf, cf, vf;
  bool alive;
  bool segment_start;    // the track (re)started here: do not smooth across
};

struct Filter {
  const KeypointCleanerOptions& o;
  double q11, q12, q22;  // process noise for dt = 1 frame

  explicit Filter(const KeypointCleanerOptions& opt) : o(opt) {
    const double a2 = opt.acceleration_sd_px * opt.acceleration_sd_px;
    q11 = a2 / 4.0;  // discrete white-noise acceleration: G = [1/2, 1]
    q12 = a2 / 2.0;
    q22 = a2;
  }

  double meas_var(float confidence) const {
    const double s = o.measurement_sd_px / std::max(static_cast<double>(confidence), o.confidence_floor);
    return s * s;
  }

  static void predict(Track& t, const Filter& f) {
    t.x += t.vx;
    t.y += t.vy;
    const double p = t.p + 2 * t.c + t.v + f.q11;
    const double c = t.c + t.v + f.q12;
    const double v = t.v + f.q22;
    t.p = p; t.c = c; t.v = v;
  }

  // Squared Mahalanobis distance of a measurement from the prediction.
  double d2(const Track& t, const Keypoint2& z) const {
    const double dx = z.x_px - t.x, dy = z.y_px - t.y;
    return (dx * dx + dy * dy) / (t.p + meas_var(z.confidence));
  }

  void update(Track& t, const Keypoint2& z) const {
    const double s = t.p + meas_var(z.confidence);
    const double kp = t.p / s, kv = t.c / s;
    const double dx = z.x_px - t.x, dy = z.y_px - t.y;
    t.x += kp * dx; t.y += kp * dy;
    t.vx += kv * dx; t.vy += kv * dy;
    const double p = (1 - kp) * t.p, c = (1 - kp) * t.c, v = t.v - kv * t.c;
    t.p = p; t.c = c; t.v = v;
  }

  void init(Track& t, const Keypoint2& z) const {
    t.alive = true;
    t.x = z.x_px; t.y = z.y_px; t.vx = t.vy = 0;
    t.p = meas_var(z.confidence);
    t.c = 0;
    t.v = 100.0;  // velocity unknown: (10 px/frame)^2
    t.gap = 0;
    t.rejections = 0;
  }
};

}  // namespace

Status KeypointCleanerOptions::check() const {
  if (!(measurement_sd_px > 0)) return invalid_argument("measurement_sd_px must be > 0");
  if (!(acceleration_sd_px > 0)) return invalid_argument("acceleration_sd_px must be > 0");
  if (!(gate_chi2 > 0)) return invalid_argument("gate_chi2 must be > 0");
  if (!(confidence_floor > 0 && confidence_floor <= 1)) return invalid_argument("confidence_floor must be in (0, 1]");
  if (max_gap_frames < 0) return invalid_argument("max_gap_frames must be >= 0");
  if (reinit_after_rejections < 1) return invalid_argument("reinit_after_rejections must be >= 1");
  return Status::ok();
}

namespace {

// Left/right swap test on each pair that has both tracks and both measurements: the mirrored
// assignment, clearly cheaper and inside the gate, swaps the measurements.
void swap_mirrored(const std::array<Track, kJointCount>& tracks, std::array<Keypoint2, kJointCount>& z, const Filter& filter, int r,
                   CleanedKeypoints* out) {
  const KeypointCleanerOptions& o = filter.o;
  for (int j = 0; j < kJointCount; ++j) {
    const Joint right = joint_at(j);
    if (!is_right(right)) continue;
    const Joint left = mirror(right);
    const Track& tr = tracks[static_cast<std::size_t>(index(right))];
    const Track& tl = tracks[static_cast<std::size_t>(index(left))];
    Keypoint2& zr = z[static_cast<std::size_t>(index(right))];
    Keypoint2& zl = z[static_cast<std::size_t>(index(left))];
    if (!tr.alive || !tl.alive || zr.confidence <= 0 || zl.confidence <= 0) continue;
    const double direct = filter.d2(tr, zr) + filter.d2(tl, zl);
    const double mirrored = filter.d2(tr, zl) + filter.d2(tl, zr);
    if (mirrored + o.swap_margin < direct && std::min(filter.d2(tr, zl), filter.d2(tl, zr)) < o.gate_chi2) {
      std::swap(zr, zl);
      out->flags[KeypointSequence::at(r, right)] |= kSwapped;
      out->flags[KeypointSequence::at(r, left)] |= kSwapped;
      ++out->swapped;
    }
  }
}

// One joint's measurement (confidence 0: none) into its track; returns whether the track
// (re)started here.
bool assimilate(Track& t, const Keypoint2& z, const Filter& filter, std::uint8_t& flag, int* rejected) {
  const KeypointCleanerOptions& o = filter.o;
  if (z.confidence > 0) {
    if (!t.alive) {
      filter.init(t, z);
      flag |= kMeasured;
      return true;
    }
    if (filter.d2(t, z) <= o.gate_chi2) {
      filter.update(t, z);
      t.gap = 0;
      t.rejections = 0;
      flag |= kMeasured;
      return false;
    }
    if (++t.rejections >= o.reinit_after_rejections) {
      // The track, not the detections, is wrong: restart on the measurement.
      filter.init(t, z);
      flag |= kMeasured;
      return true;
    }
    flag |= kRejected;
    ++*rejected;
    if (++t.gap > o.max_gap_frames) t.alive = false;
  } else if (t.alive && ++t.gap > o.max_gap_frames) {
    t.alive = false;
  }
  return false;
}

// RTS smoothing of one step against the smoothed next one. With F = [[1, 1], [0, 1]] the
// predicted covariance of frame r+1 is F P_r F' + Q, and the gain is C = P_r F' P_pred^-1.
void rts_step(Step& s, const Step& n, const Filter& filter) {
  const double pp = s.pf + 2 * s.cf + s.vf + filter.q11, cp = s.cf + s.vf + filter.q12, vp = s.vf + filter.q22;
  const double det = pp * vp - cp * cp;
  if (!(det > 0)) return;
  // A = P F' = [[p + c, c], [c + v, v]]; C = A * inv(Ppred).
  const double a11 = s.pf + s.cf, a12 = s.cf, a21 = s.cf + s.vf, a22 = s.vf;
  const double i11 = vp / det, i12 = -cp / det, i22 = pp / det;
  const double c11 = a11 * i11 + a12 * i12, c12 = a11 * i12 + a12 * i22;
  const double c21 = a21 * i11 + a22 * i12, c22 = a21 * i12 + a22 * i22;
  // Smoothed next state minus predicted next state (n holds the smoothed values by now).
  const double ex = n.xf - (s.xf + s.vxf), evx = n.vxf - s.vxf;
  const double ey = n.yf - (s.yf + s.vyf), evy = n.vyf - s.vyf;
  s.xf += c11 * ex + c12 * evx;
  s.vxf += c21 * ex + c22 * evx;
  s.yf += c11 * ey + c12 * evy;
  s.vyf += c21 * ey + c22 * evy;
  // Covariance: P_s = P + C (P_s,next - P_pred) C'.
  const double d11 = n.pf - pp, d12 = n.cf - cp, d22 = n.vf - vp;
  const double p = s.pf + c11 * (c11 * d11 + c12 * d12) + c12 * (c11 * d12 + c12 * d22);
  const double c = s.cf + c11 * (c21 * d11 + c22 * d12) + c12 * (c21 * d12 + c22 * d22);
  const double v = s.vf + c21 * (c21 * d11 + c22 * d12) + c22 * (c21 * d12 + c22 * d22);
  s.pf = p; s.cf = c; s.vf = v;
}

// Backwards within each live segment, never across skipped frames (the smoother stays exact).
void rts_smooth(std::vector<Step>& steps, const std::vector<std::int64_t>& frame_index, const Filter& filter) {
  const int rows = static_cast<int>(frame_index.size());
  for (int j = 0; j < kJointCount; ++j)
    for (int r = rows - 2; r >= 0; --r) {
      Step& s = steps[static_cast<std::size_t>(r) * kJointCount + static_cast<std::size_t>(j)];
      const Step& n = steps[static_cast<std::size_t>(r + 1) * kJointCount + static_cast<std::size_t>(j)];
      if (!s.alive || !n.alive || n.segment_start) continue;
      if (frame_index[static_cast<std::size_t>(r + 1)] - frame_index[static_cast<std::size_t>(r)] != 1) continue;
      rts_step(s, n, filter);
    }
}

// The cleaned positions, flags and confidences from the (smoothed) steps.
void write_cleaned(const std::vector<Step>& steps, const KeypointSequence& in, const KeypointCleanerOptions& o, CleanedKeypoints* out) {
  for (int r = 0; r < in.frame_count(); ++r)
    for (int j = 0; j < kJointCount; ++j) {
      const Step& s = steps[static_cast<std::size_t>(r) * kJointCount + static_cast<std::size_t>(j)];
      Keypoint2& k = out->keypoints.keypoints[KeypointSequence::at(r, joint_at(j))];
      std::uint8_t& flag = out->flags[KeypointSequence::at(r, joint_at(j))];
      const Keypoint2 raw = in.keypoints[KeypointSequence::at(r, joint_at(j))];
      if (!s.alive) {
        k = {};
        continue;
      }
      if (!(flag & kMeasured)) {
        flag |= kFilled;
        ++out->filled;
      }
      // Confidence: the detector's where measured, decaying with the model's uncertainty where filled.
      const float conf = (flag & kMeasured) ? std::max(raw.confidence, 0.05f)
                                            : static_cast<float>(o.measurement_sd_px * o.measurement_sd_px / (s.pf + o.measurement_sd_px * o.measurement_sd_px));
      k = {static_cast<float>(s.xf), static_cast<float>(s.yf), std::min(conf, 1.0f)};
    }
}

// The forward filter over every row, filling `steps`. First pass (keep == nullptr): the swap
// test and the gate decide, and `z` receives the measurements after the swaps. Second pass: `z`
// as the first left it, `keep` says which measurements count, and tracks restart where the
// first pass's did (`restarts`).
void forward_pass(const KeypointSequence& in, const Filter& filter, std::vector<Keypoint2>* z, const std::vector<std::uint8_t>* keep,
                  const std::vector<Step>* restarts, std::vector<Step>* steps, CleanedKeypoints* out) {
  const KeypointCleanerOptions& o = filter.o;
  const int rows = in.frame_count();
  std::array<Track, kJointCount> tracks{};
  for (int r = 0; r < rows; ++r) {
    // Frames skipped in the index are predicted through as missing measurements.
    const std::int64_t skipped = r == 0 ? 0 : in.frame_index[static_cast<std::size_t>(r)] - in.frame_index[static_cast<std::size_t>(r - 1)] - 1;
    std::array<Keypoint2, kJointCount> row;
    for (int j = 0; j < kJointCount; ++j) {
      Track& t = tracks[static_cast<std::size_t>(j)];
      if (t.alive) {
        for (std::int64_t s = 0; s < std::min<std::int64_t>(skipped, o.max_gap_frames + 1); ++s) Filter::predict(t, filter);
        t.gap += static_cast<int>(std::min<std::int64_t>(skipped, 1 << 20));
        if (t.gap > o.max_gap_frames) t.alive = false;
      }
      if (t.alive) Filter::predict(t, filter);
      row[static_cast<std::size_t>(j)] = (*z)[KeypointSequence::at(r, joint_at(j))];
    }
    if (!keep) swap_mirrored(tracks, row, filter, r, out);
    for (int j = 0; j < kJointCount; ++j) {
      const std::size_t at = KeypointSequence::at(r, joint_at(j));
      Track& t = tracks[static_cast<std::size_t>(j)];
      bool segment_start = false;
      if (!keep) {
        segment_start = assimilate(t, row[static_cast<std::size_t>(j)], filter, out->flags[at], &out->rejected);
        (*z)[at] = row[static_cast<std::size_t>(j)];
      } else {
        Keypoint2 m = row[static_cast<std::size_t>(j)];
        if (m.confidence > 0 && !(*keep)[at]) {
          out->flags[at] |= kRejected;
          ++out->rejected;
          m.confidence = 0;
        }
        if (m.confidence > 0 && (!t.alive || (*restarts)[at].segment_start)) {
          filter.init(t, m);
          out->flags[at] |= kMeasured;
          segment_start = true;
        } else if (m.confidence > 0) {
          filter.update(t, m);
          t.gap = 0;
          out->flags[at] |= kMeasured;
        } else if (t.alive && ++t.gap > o.max_gap_frames) {
          t.alive = false;
        }
      }
      (*steps)[at] = {t.x, t.y, t.vx, t.vy, t.p, t.c, t.v, t.alive, segment_start};
    }
  }
}

// Which measurements lie within the gate of the smoothed track (a measurement where the track
// is not alive starts one).
std::vector<std::uint8_t> keep_by_smoothed(const std::vector<Step>& steps, const std::vector<Keypoint2>& z, const Filter& filter) {
  std::vector<std::uint8_t> keep(z.size(), 1);
  for (std::size_t i = 0; i < z.size(); ++i) {
    const Step& s = steps[i];
    if (z[i].confidence <= 0 || !s.alive) continue;
    const double dx = z[i].x_px - s.xf, dy = z[i].y_px - s.yf;
    keep[i] = (dx * dx + dy * dy) / (s.pf + filter.meas_var(z[i].confidence)) <= filter.o.gate_chi2;
  }
  return keep;
}

}  // namespace

Result<CleanedKeypoints> clean_keypoints(const KeypointSequence& in, const KeypointCleanerOptions& o) {
  MVALIGN_RETURN_IF_ERROR(o.check());
  const int rows = in.frame_count();
  for (int r = 1; r < rows; ++r)
    if (in.frame_index[static_cast<std::size_t>(r)] <= in.frame_index[static_cast<std::size_t>(r - 1)])
      return invalid_argument("keypoint frames must increase: frame " + std::to_string(in.frame_index[static_cast<std::size_t>(r)]) +
                              " follows " + std::to_string(in.frame_index[static_cast<std::size_t>(r - 1)]));
  const Filter filter(o);
  CleanedKeypoints out;
  out.keypoints = in;
  out.flags.assign(in.keypoints.size(), 0);
  std::vector<Keypoint2> z(in.keypoints);
  for (Keypoint2& m : z)
    if (m.confidence < o.min_confidence || !std::isfinite(m.x_px) || !std::isfinite(m.y_px)) m.confidence = 0;
  std::vector<Step> steps(static_cast<std::size_t>(rows) * kJointCount);
  forward_pass(in, filter, &z, nullptr, nullptr, &steps, &out);
  if (o.smooth) {
    rts_smooth(steps, in.frame_index, filter);
    if (o.symmetric_gate) {
      const std::vector<std::uint8_t> keep = keep_by_smoothed(steps, z, filter);
      const std::vector<Step> first = std::move(steps);
      steps.assign(first.size(), Step{});
      for (std::uint8_t& f : out.flags) f &= kSwapped;  // the swaps stand; the rest is decided again
      out.rejected = 0;
      forward_pass(in, filter, &z, &keep, &first, &steps, &out);
      rts_smooth(steps, in.frame_index, filter);
    }
  }
  write_cleaned(steps, in, o, &out);
  return out;
}

}  // namespace mvalign
