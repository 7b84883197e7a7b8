#include "app/alignment_output.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>

#include "formats/file_bytes.hpp"
#include "formats/text/delimited.hpp"
#include "formats/text/json.hpp"

namespace mvalign::app {
namespace {

std::string fmt(const char* f, double v) {
  char b[64];
  std::snprintf(b, sizeof b, f, v);
  return b;
}

std::string num(double v) { return std::isfinite(v) ? fmt("%.6g", v) : "null"; }

}  // namespace

std::string alignment_csv(const AlignmentRecord& rec) {
  JointTable t;
  for (const FrameAlignment& f : rec.frames) {
    t.video_frame.push_back(f.video_frame);
    t.mocap_time_s.push_back(f.mocap_time_s);
    t.joints.push_back(f.projected_px);
  }
  return joint_table_csv(t);
}

std::string alignment_json(const AlignmentRecord& rec, const std::string& inputs_json) {
  const CameraCalibration& c = rec.camera.camera;
  const Intrinsics& in = c.intrinsics;
  const Eigen::Quaterniond& q = c.cam_from_world.rotation;
  const Eigen::Vector3d& t = c.cam_from_world.translation;
  std::string o = "{\n  \"format\": \"mvalign-alignment\",\n  \"version\": 1,\n  \"inputs\": " + inputs_json + ",\n";
  o += "  \"camera\": {\"width_px\": " + std::to_string(in.width_px) + ", \"height_px\": " + std::to_string(in.height_px) +
       ", \"fx_px\": " + num(in.fx_px) + ", \"fy_px\": " + num(in.fy_px) + ", \"cx_px\": " + num(in.cx_px) + ", \"cy_px\": " +
       num(in.cy_px) + ", \"distortion\": [" + num(in.distortion[0]) + ", " + num(in.distortion[1]) + ", " + num(in.distortion[2]) +
       ", " + num(in.distortion[3]) + ", " + num(in.distortion[4]) + "],\n    \"cam_from_world\": {\"qw\": " + num(q.w()) +
       ", \"qx\": " + num(q.x()) + ", \"qy\": " + num(q.y()) + ", \"qz\": " + num(q.z()) + ", \"tx_m\": " + num(t.x()) +
       ", \"ty_m\": " + num(t.y()) + ", \"tz_m\": " + num(t.z()) + "},\n    \"rotation_sd_deg\": " + num(rec.camera.rotation_sd_deg) +
       ", \"position_sd_m\": " + num(rec.camera.position_sd_m) + ", \"mean_distance_px\": " + num(rec.camera.mean_distance_px) +
       ", \"inlier_fraction\": " + num(rec.camera.inlier_fraction) + "},\n";
  const LinearTimeMap& g = rec.global;
  o += "  \"global_temporal\": {\"scale\": " + num(g.scale) + ", \"offset_s\": " + num(g.offset_s) + ", \"confidence\": " +
       num(g.confidence) + ", \"peak_ratio\": " + num(g.peak_ratio) + ", \"peak_correlation\": " + num(g.peak_correlation) +
       ", \"drift_ppm\": " + num(g.drift_ppm) + "},\n";
  const PairingResult& p = rec.pairing;
  o += "  \"pairing\": {\"asked\": ";
  json::append_quoted(&o, p.asked);
  o += ", \"together\": " + std::string(p.together ? "true" : "false") + ", \"reason\": ";
  json::append_quoted(&o, p.reason);
  o += ", \"line_share\": " + num(p.line_share) + ", \"line_px\": " + num(p.line_px) + ", \"warp_px\": " + num(p.warp_px);
  if (p.together)
    o += ", \"line\": {\"scale\": " + fmt("%.9f", p.line.scale) + ", \"offset_s\": " + fmt("%.6f", p.line.offset_s) + ", \"drift_ppm\": " +
         num(p.line.drift_ppm) + "}, \"frames_before_mocap\": " + std::to_string(p.rows_before_mocap) + ", \"frames_after_mocap\": " +
         std::to_string(p.rows_after_mocap);
  o += "},\n  \"credibility\": {\"credible\": " + std::string(rec.credibility.credible ? "true" : "false") + ", \"residual_share\": " +
       num(rec.credibility.residual_share) + ", \"time_contrast\": " + num(rec.credibility.time_contrast) + ", \"camera_inliers\": " +
       num(rec.credibility.camera_inliers) + ", \"parts\": [";
  for (std::size_t i = 0; i < rec.credibility.parts.size(); ++i) {
    const CredibilityPart& part = rec.credibility.parts[i];
    o += std::string(i ? ", " : "") + "{\"name\": \"" + part.name + "\", \"ok\": " + (part.ok ? "true" : "false") + ", \"detail\": ";
    json::append_quoted(&o, part.detail);
    o += "}";
  }
  o += "]},\n";
  o += "  \"converged\": " + std::string(rec.converged ? "true" : "false") + ",\n  \"history\": [";
  for (std::size_t i = 0; i < rec.history.size(); ++i)
    o += std::string(i ? ", " : "") + "{\"warp_change_frames\": " + num(rec.history[i].warp_change_frames) +
         ", \"camera_distance_px\": " + num(rec.history[i].camera_distance_px) + ", \"ctw_iterations\": " +
         std::to_string(rec.history[i].ctw_iterations) + "}";
  o += "],\n  \"warnings\": [";
  for (std::size_t i = 0; i < rec.warnings.size(); ++i) {
    o += i ? ", " : "";
    json::append_quoted(&o, rec.warnings[i]);
  }
  o += "],\n  \"hypotheses\": [";
  for (std::size_t i = 0; i < rec.hypotheses.size(); ++i) {
    const StartHypothesis& h = rec.hypotheses[i];
    o += std::string(i ? ", " : "") + "{\"name\": ";
    json::append_quoted(&o, h.name);
    o += ", \"first_mocap_s\": " + num(h.first_mocap_s) + ", \"last_mocap_s\": " + num(h.last_mocap_s) + ", \"screen_px\": " + num(h.screen_px) +
         ", \"final_px\": " + num(h.final_px) + "}";
  }
  o += "],\n  \"cleaning\": {\"rejected\": " + std::to_string(rec.cleaned.rejected) + ", \"swapped\": " +
       std::to_string(rec.cleaned.swapped) + ", \"filled\": " + std::to_string(rec.cleaned.filled) + "},\n";
  o += "  \"joints\": [";
  for (int j = 0; j < kJointCount; ++j) o += std::string(j ? ", " : "") + "\"" + std::string(joint_name(joint_at(j))) + "\"";
  o += "],\n  \"frames\": [\n";
  for (std::size_t i = 0; i < rec.frames.size(); ++i) {
    const FrameAlignment& f = rec.frames[i];
    o += "    {\"video_frame\": " + std::to_string(f.video_frame) + ", \"mocap_time_s\": " + fmt("%.6f", f.mocap_time_s) +
         ", \"offset_px\": [" + fmt("%.2f", f.offset_px.x()) + ", " + fmt("%.2f", f.offset_px.y()) + "], \"residual_px\": [";
    for (int j = 0; j < kJointCount; ++j) o += std::string(j ? ", " : "") + (f.residual_px[static_cast<std::size_t>(j)] < 0 ? "null" : fmt("%.2f", f.residual_px[static_cast<std::size_t>(j)]));
    o += "], \"flags\": [";
    for (int j = 0; j < kJointCount; ++j) o += std::string(j ? ", " : "") + std::to_string(f.flags[static_cast<std::size_t>(j)]);
    o += "], \"confidence\": [";
    for (int j = 0; j < kJointCount; ++j) o += std::string(j ? ", " : "") + fmt("%.3f", f.confidence[static_cast<std::size_t>(j)]);
    o += "]}" + std::string(i + 1 < rec.frames.size() ? "," : "") + "\n";
  }
  o += "  ]\n}\n";
  return o;
}

std::string describe_hypothesis(const StartHypothesis& h) {
  std::string d = h.name + ": video on mocap " + fmt("%.2f", h.first_mocap_s) + "-" + fmt("%.2f", h.last_mocap_s) + " s";
  if (std::isfinite(h.screen_px)) d += ", screened " + fmt("%.2f", h.screen_px) + " px";
  d += std::isfinite(h.final_px) ? ", final fit " + fmt("%.2f", h.final_px) + " px" : ", not run";
  return d;
}

std::string alignment_report(const AlignmentRecord& rec, const std::string& title) {
  std::string r = "# " + title + "\n\n";
  if (!rec.credibility.credible) {
    r += "**Not credible**: this alignment is the method's best fit, but its ";
    std::string failed;
    for (const CredibilityPart& p : rec.credibility.parts)
      if (!p.ok) failed += (failed.empty() ? "" : ", ") + p.name;
    r += failed + " do not hold up (below). Are the mocap and the video of the same routine?\n\n";
  }
  const CameraCalibration& c = rec.camera.camera;
  const Eigen::Vector3d centre = c.centre_in_world();
  r += "| | |\n|---|---|\n";
  r += "| video frames aligned | " + std::to_string(rec.frames.size()) + " |\n";
  r += "| global offset | mocap time = " + fmt("%.6f", rec.global.scale) + " x video time + " + fmt("%.3f", rec.global.offset_s) +
       " s (confidence " + fmt("%.2f", rec.global.confidence) + ", drift " + fmt("%.0f", rec.global.drift_ppm) + " ppm) |\n";
  r += "| camera | f " + fmt("%.1f", c.intrinsics.fx_px) + " px, centre (" + fmt("%.3f", centre.x()) + ", " + fmt("%.3f", centre.y()) +
       ", " + fmt("%.3f", centre.z()) + ") m, posterior sd " + fmt("%.3f", rec.camera.rotation_sd_deg) + " deg / " +
       fmt("%.4f", rec.camera.position_sd_m) + " m |\n";
  r += "| reprojection | mean clamped distance " + fmt("%.2f", rec.camera.mean_distance_px) + " px, inliers " +
       fmt("%.1f", 100 * rec.camera.inlier_fraction) + "% |\n";
  if (rec.pairing.asked == "known") {
    r += "| timing | known (given): only the camera and the per-frame offsets were fitted |\n";
  } else if (rec.pairing.together) {
    r += "| pairing | recorded together (" + std::string(rec.pairing.asked == "together" ? "as asked" : "decided from the data") +
         "): mocap time = " + fmt("%.6f", rec.pairing.line.scale) + " x video time + " + fmt("%.4f", rec.pairing.line.offset_s) + " s, drift " +
         fmt("%.0f", rec.pairing.line.drift_ppm) + " ppm; " + std::to_string(rec.pairing.rows_before_mocap) + " video frames before the mocap, " +
         std::to_string(rec.pairing.rows_after_mocap) + " after |\n";
  } else {
    r += "| pairing | recorded apart (" + std::string(rec.pairing.asked == "apart" ? "as asked" : "decided from the data") + "): the CTW time warp |\n";
  }
  if (!rec.pairing.reason.empty()) r += "| why | " + rec.pairing.reason + " |\n";
  r += "| rounds | " + std::to_string(rec.history.size()) + (rec.converged ? " (converged)" : " (not converged)") + " |\n";
  r += "| cleaning | " + std::to_string(rec.cleaned.rejected) + " detections rejected, " + std::to_string(rec.cleaned.swapped) +
       " left/right swaps, " + std::to_string(rec.cleaned.filled) + " joints filled |\n\n";
  if (!rec.warnings.empty()) {
    r += "**Warnings**\n\n";
    for (const auto& w : rec.warnings) r += "- " + w + "\n";
    r += "\n";
  }
  if (rec.hypotheses.size() > 1) {
    r += "**Starting warps tried** (the first won)\n\n";
    for (const StartHypothesis& h : rec.hypotheses) r += "- " + describe_hypothesis(h) + "\n";
    r += "\n";
  }
  r += "## Credibility: " + std::string(rec.credibility.credible ? "credible" : "**not credible**") + "\n\n| part | | figure |\n|---|---|---|\n";
  for (const CredibilityPart& p : rec.credibility.parts) r += "| " + p.name + " | " + (p.ok ? "ok" : "**no**") + " | " + p.detail + " |\n";
  r += "\n";
  r += "## Residuals: detected joints against the aligned mocap [px]\n\n| joint | mean +- sd | median | % detected |\n|---|---|---|---|\n";
  std::array<std::vector<double>, kJointCount> res;
  for (const FrameAlignment& f : rec.frames)
    for (int j = 0; j < kJointCount; ++j)
      if (f.residual_px[static_cast<std::size_t>(j)] >= 0) res[static_cast<std::size_t>(j)].push_back(f.residual_px[static_cast<std::size_t>(j)]);
  for (int j = 0; j < kJointCount; ++j) {
    std::vector<double> v = res[static_cast<std::size_t>(j)];
    double mean = 0, var = 0;
    for (double x : v) mean += x;
    mean = v.empty() ? 0 : mean / static_cast<double>(v.size());
    for (double x : v) var += (x - mean) * (x - mean);
    std::sort(v.begin(), v.end());
    r += "| " + std::string(joint_name(joint_at(j))) + " | " + fmt("%.1f", mean) + " +- " +
         fmt("%.1f", v.empty() ? 0 : std::sqrt(var / static_cast<double>(v.size()))) + " | " + fmt("%.1f", v.empty() ? 0 : v[v.size() / 2]) +
         " | " + fmt("%.1f", rec.frames.empty() ? 0 : 100.0 * static_cast<double>(v.size()) / static_cast<double>(rec.frames.size())) + " |\n";
  }
  r += "\n## Convergence\n\n| round | warp change [video frames] | camera distance [px] | CTW iterations |\n|---|---|---|---|\n";
  for (std::size_t i = 0; i < rec.history.size(); ++i)
    r += "| " + std::to_string(i + 1) + " | " + fmt("%.3f", rec.history[i].warp_change_frames) + " | " +
         fmt("%.2f", rec.history[i].camera_distance_px) + " | " + std::to_string(rec.history[i].ctw_iterations) + " |\n";
  return r;
}

ErrorTable error_table(const JointTable& truth, const JointTable& est) {
  std::map<std::int64_t, std::size_t> row_of;
  for (std::size_t i = 0; i < est.video_frame.size(); ++i) row_of[est.video_frame[i]] = i;
  std::array<std::vector<double>, kJointCount> err;
  std::array<int, kJointCount> expected{};
  for (std::size_t i = 0; i < truth.video_frame.size(); ++i) {
    const auto it = row_of.find(truth.video_frame[i]);
    for (int j = 0; j < kJointCount; ++j) {
      const Eigen::Vector2d& t = truth.joints[i][static_cast<std::size_t>(j)];
      if (!t.allFinite()) continue;
      ++expected[static_cast<std::size_t>(j)];
      if (it == row_of.end()) continue;
      const Eigen::Vector2d& e = est.joints[it->second][static_cast<std::size_t>(j)];
      if (e.allFinite()) err[static_cast<std::size_t>(j)].push_back((e - t).norm());
    }
  }
  auto stats = [](std::vector<double> v, int total) {
    JointErrors s;
    s.count = static_cast<int>(v.size());
    s.located_percent = total > 0 ? 100.0 * static_cast<double>(v.size()) / total : 0;
    if (v.empty()) return s;
    for (double x : v) s.mean += x;
    s.mean /= static_cast<double>(v.size());
    for (double x : v) s.sd += (x - s.mean) * (x - s.mean);
    s.sd = std::sqrt(s.sd / static_cast<double>(v.size()));
    std::nth_element(v.begin(), v.begin() + static_cast<long>(v.size() / 2), v.end());
    s.median = v[v.size() / 2];
    return s;
  };
  ErrorTable t;
  std::vector<double> all;
  int total = 0;
  for (int j = 0; j < kJointCount; ++j) {
    t.joints[static_cast<std::size_t>(j)] = stats(err[static_cast<std::size_t>(j)], expected[static_cast<std::size_t>(j)]);
    all.insert(all.end(), err[static_cast<std::size_t>(j)].begin(), err[static_cast<std::size_t>(j)].end());
    total += expected[static_cast<std::size_t>(j)];
  }
  t.all = stats(all, total);
  return t;
}

std::string format_error_tables(const ErrorTable& ours, const ErrorTable* raw) {
  std::string s = raw ? "| joint | detections: mean +- sd | median | % located | aligned: mean +- sd | median | % located |\n|---|---|---|---|---|---|---|\n"
                      : "| joint | aligned: mean +- sd | median | % located |\n|---|---|---|---|\n";
  auto cells = [](const JointErrors& e) {
    return fmt("%.1f", e.mean) + " +- " + fmt("%.1f", e.sd) + " | " + fmt("%.1f", e.median) + " | " + fmt("%.1f", e.located_percent);
  };
  for (int j = 0; j <= kJointCount; ++j) {
    const bool total = j == kJointCount;
    const std::string name = total ? "all joints" : std::string(joint_name(joint_at(j)));
    const JointErrors& o = total ? ours.all : ours.joints[static_cast<std::size_t>(j)];
    s += "| " + name + " | " + (raw ? cells(total ? raw->all : raw->joints[static_cast<std::size_t>(j)]) + " | " : "") + cells(o) + " |\n";
  }
  return s;
}

}  // namespace mvalign::app
