#include "app/plots.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <map>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

namespace mvalign::app {
namespace {

constexpr int kW = 900, kH = 520, kLeft = 80, kRight = 20, kTop = 40, kBottom = 60;

// A "nice" tick step for a range: 1, 2 or 5 times a power of ten.
double tick_step(double range) {
  const double raw = range / 6;
  const double p = std::pow(10, std::floor(std::log10(std::max(raw, 1e-12))));
  for (double m : {1.0, 2.0, 5.0, 10.0})
    if (raw <= m * p) return m * p;
  return 10 * p;
}

std::string label_of(double v) {
  char b[32];
  std::snprintf(b, sizeof b, "%g", std::abs(v) < 1e-12 ? 0.0 : v);
  return b;
}

struct Frame {
  double x0, x1, y0, y1;
  cv::Point at(double x, double y) const {
    return {kLeft + static_cast<int>((x - x0) / (x1 - x0) * (kW - kLeft - kRight)),
            kH - kBottom - static_cast<int>((y - y0) / (y1 - y0) * (kH - kTop - kBottom))};
  }
};

void draw_axes(cv::Mat& img, const Frame& f, const std::string& title, const std::string& xl, const std::string& yl, bool x_ticks) {
  const cv::Scalar ink(40, 40, 40), grid(225, 225, 225);
  const double ys = tick_step(f.y1 - f.y0);
  for (double y = std::ceil(f.y0 / ys) * ys; y <= f.y1 + 1e-9; y += ys) {
    cv::line(img, f.at(f.x0, y), f.at(f.x1, y), grid, 1);
    cv::putText(img, label_of(y), {6, f.at(f.x0, y).y + 5}, cv::FONT_HERSHEY_SIMPLEX, 0.45, ink, 1, cv::LINE_AA);
  }
  if (x_ticks) {
    const double xs = tick_step(f.x1 - f.x0);
    for (double x = std::ceil(f.x0 / xs) * xs; x <= f.x1 + 1e-9; x += xs) {
      cv::line(img, f.at(x, f.y0), f.at(x, f.y1), grid, 1);
      cv::putText(img, label_of(x), {f.at(x, f.y0).x - 12, kH - kBottom + 20}, cv::FONT_HERSHEY_SIMPLEX, 0.45, ink, 1, cv::LINE_AA);
    }
  }
  cv::rectangle(img, f.at(f.x0, f.y1), f.at(f.x1, f.y0), ink, 1);
  cv::putText(img, title, {kLeft, 26}, cv::FONT_HERSHEY_SIMPLEX, 0.65, ink, 1, cv::LINE_AA);
  cv::putText(img, xl, {kW / 2 - 60, kH - 15}, cv::FONT_HERSHEY_SIMPLEX, 0.5, ink, 1, cv::LINE_AA);
  cv::putText(img, yl, {kLeft, kTop + 16}, cv::FONT_HERSHEY_SIMPLEX, 0.45, ink, 1, cv::LINE_AA);
}

Status save(const std::filesystem::path& png, const cv::Mat& img) {
  try {
    if (!cv::imwrite(png.string(), img)) return Status(ErrorCode::kIo, png.string() + ": cannot write the PNG");
  } catch (const cv::Exception& e) {
    return Status(ErrorCode::kIo, png.string() + ": " + e.msg);
  }
  return Status::ok();
}

}  // namespace

Status write_line_plot(const std::filesystem::path& png, const std::string& title, const std::string& x_label,
                       const std::string& y_label, const std::vector<Series>& series) {
  Frame f{1e300, -1e300, 1e300, -1e300};
  for (const Series& s : series)
    for (std::size_t i = 0; i < s.x.size() && i < s.y.size(); ++i) {
      if (!std::isfinite(s.x[i]) || !std::isfinite(s.y[i])) continue;
      f.x0 = std::min(f.x0, s.x[i]); f.x1 = std::max(f.x1, s.x[i]);
      f.y0 = std::min(f.y0, s.y[i]); f.y1 = std::max(f.y1, s.y[i]);
    }
  if (!(f.x1 > f.x0)) { f.x0 = 0; f.x1 = 1; }
  if (!(f.y1 > f.y0)) { f.y0 -= 1; f.y1 += 1; }
  const double pad = 0.04 * (f.y1 - f.y0);
  f.y0 -= pad;
  f.y1 += pad;
  cv::Mat img(kH, kW, CV_8UC3, cv::Scalar(255, 255, 255));
  draw_axes(img, f, title, x_label, y_label, true);
  int legend_y = kTop + 18;
  for (const Series& s : series) {
    const cv::Scalar c(s.bgr[0], s.bgr[1], s.bgr[2]);
    std::vector<cv::Point> pts;
    for (std::size_t i = 0; i < s.x.size() && i < s.y.size(); ++i)
      if (std::isfinite(s.x[i]) && std::isfinite(s.y[i])) pts.push_back(f.at(s.x[i], s.y[i]));
    if (pts.size() >= 2) cv::polylines(img, pts, false, c, 2, cv::LINE_AA);
    cv::line(img, {kW - 230, legend_y - 4}, {kW - 205, legend_y - 4}, c, 2);
    cv::putText(img, s.label, {kW - 198, legend_y}, cv::FONT_HERSHEY_SIMPLEX, 0.45, cv::Scalar(40, 40, 40), 1, cv::LINE_AA);
    legend_y += 18;
  }
  return save(png, img);
}

Status write_bar_plot(const std::filesystem::path& png, const std::string& title, const std::string& y_label,
                      const std::vector<std::string>& names, const std::vector<double>& values) {
  double top = 1e-9;
  for (double v : values) top = std::max(top, std::isfinite(v) ? v : 0.0);
  Frame f{0, static_cast<double>(std::max<std::size_t>(names.size(), 1)), 0, top * 1.1};
  cv::Mat img(kH, kW, CV_8UC3, cv::Scalar(255, 255, 255));
  draw_axes(img, f, title, "", y_label, false);
  for (std::size_t i = 0; i < names.size() && i < values.size(); ++i) {
    const double v = std::isfinite(values[i]) ? values[i] : 0;
    cv::rectangle(img, f.at(i + 0.15, 0), f.at(i + 0.85, v), cv::Scalar(200, 80, 30), cv::FILLED);
    cv::putText(img, names[i], {f.at(i + 0.1, 0).x, kH - kBottom + 18 + 14 * static_cast<int>(i % 2)}, cv::FONT_HERSHEY_SIMPLEX, 0.38,
                cv::Scalar(40, 40, 40), 1, cv::LINE_AA);
  }
  return save(png, img);
}

Result<std::vector<std::string>> write_alignment_plots(const std::filesystem::path& dir, const AlignmentRecord& rec, double video_rate_hz) {
  std::vector<std::string> written;
  Series warp{"warp (CTW)", {}, {}, {200, 80, 30}}, linear{"global linear map", {}, {}, {60, 160, 60}};
  Series residual{"mean residual", {}, {}, {200, 80, 30}};
  std::array<std::vector<double>, kJointCount> per_joint;
  std::vector<double> all;
  for (const FrameAlignment& f : rec.frames) {
    const double t = static_cast<double>(f.video_frame) / video_rate_hz;
    warp.x.push_back(t);
    warp.y.push_back(f.mocap_time_s);
    linear.x.push_back(t);
    linear.y.push_back(rec.global.mocap_time_s(t));
    double sum = 0;
    int n = 0;
    for (int j = 0; j < kJointCount; ++j)
      if (f.residual_px[static_cast<std::size_t>(j)] >= 0) {
        sum += f.residual_px[static_cast<std::size_t>(j)];
        ++n;
        per_joint[static_cast<std::size_t>(j)].push_back(f.residual_px[static_cast<std::size_t>(j)]);
        all.push_back(f.residual_px[static_cast<std::size_t>(j)]);
      }
    residual.x.push_back(t);
    residual.y.push_back(n ? sum / n : std::nan(""));
  }
  MVALIGN_RETURN_IF_ERROR(write_line_plot(dir / "warp.png", "Time warp: mocap time of each video frame", "video time [s]",
                                          "mocap time [s]", {warp, linear}));
  written.push_back("warp.png");
  MVALIGN_RETURN_IF_ERROR(write_line_plot(dir / "residual_over_time.png", "Detected joints against the aligned mocap",
                                          "video time [s]", "mean residual [px]", {residual}));
  written.push_back("residual_over_time.png");
  std::sort(all.begin(), all.end());
  Series within{"detected joints within d of the aligned mocap", {}, {}, {200, 80, 30}};
  for (double d = 0; d <= 50; d += 0.5) {
    within.x.push_back(d);
    within.y.push_back(all.empty() ? 0 : 100.0 * static_cast<double>(std::upper_bound(all.begin(), all.end(), d) - all.begin()) /
                                           static_cast<double>(all.size()));
  }
  MVALIGN_RETURN_IF_ERROR(write_line_plot(dir / "within_d.png", "Share of joints within d pixels", "d [px]", "% of joints", {within}));
  written.push_back("within_d.png");
  std::vector<std::string> names;
  std::vector<double> means;
  for (int j = 0; j < kJointCount; ++j) {
    names.emplace_back(joint_name(joint_at(j)));
    double s = 0;
    for (double v : per_joint[static_cast<std::size_t>(j)]) s += v;
    means.push_back(per_joint[static_cast<std::size_t>(j)].empty() ? 0 : s / static_cast<double>(per_joint[static_cast<std::size_t>(j)].size()));
  }
  MVALIGN_RETURN_IF_ERROR(write_bar_plot(dir / "per_joint.png", "Mean residual per joint", "[px]", names, means));
  written.push_back("per_joint.png");
  return written;
}

namespace {

// Per video frame of `truth`: the mean error of `estimate`'s joints (NaN where none), and every
// joint error into `all` (a missing joint counts as not located: infinite).
std::vector<double> frame_errors(const JointTable& truth, const JointTable& estimate, std::vector<double>* all) {
  std::map<std::int64_t, std::size_t> row;
  for (std::size_t i = 0; i < estimate.video_frame.size(); ++i) row[estimate.video_frame[i]] = i;
  std::vector<double> per_frame;
  for (std::size_t i = 0; i < truth.video_frame.size(); ++i) {
    auto it = row.find(truth.video_frame[i]);
    double sum = 0;
    int n = 0;
    for (int j = 0; j < kJointCount; ++j) {
      const Eigen::Vector2d& t = truth.joints[i][static_cast<std::size_t>(j)];
      if (!t.allFinite()) continue;
      const Eigen::Vector2d* e = it != row.end() ? &estimate.joints[it->second][static_cast<std::size_t>(j)] : nullptr;
      const double d = e && e->allFinite() ? (*e - t).norm() : std::numeric_limits<double>::infinity();
      all->push_back(d);
      if (std::isfinite(d)) sum += d, ++n;
    }
    per_frame.push_back(n ? sum / n : std::nan(""));
  }
  return per_frame;
}

Series within_d(const std::string& label, std::vector<double> errors, std::array<int, 3> bgr) {
  std::sort(errors.begin(), errors.end());
  Series s{label, {}, {}, bgr};
  for (int d = 0; d <= 60; ++d) {
    const auto below = std::upper_bound(errors.begin(), errors.end(), static_cast<double>(d)) - errors.begin();
    s.x.push_back(d);
    s.y.push_back(errors.empty() ? 0 : 100.0 * static_cast<double>(below) / static_cast<double>(errors.size()));
  }
  return s;
}

}  // namespace

Result<std::vector<std::string>> write_truth_plots(const std::filesystem::path& dir, const JointTable& truth, const JointTable& ours,
                                                   const JointTable& raw) {
  std::vector<std::string> written;
  std::map<std::int64_t, double> ours_time;
  for (std::size_t i = 0; i < ours.video_frame.size(); ++i) ours_time[ours.video_frame[i]] = ours.mocap_time_s[i];
  Series true_warp{"true", {}, {}, {60, 160, 60}}, our_warp{"aligned", {}, {}, {200, 80, 30}};
  for (std::size_t i = 0; i < truth.video_frame.size(); ++i) {
    const double x = static_cast<double>(truth.video_frame[i]);
    true_warp.x.push_back(x);
    true_warp.y.push_back(truth.mocap_time_s[i]);
    if (auto it = ours_time.find(truth.video_frame[i]); it != ours_time.end()) our_warp.x.push_back(x), our_warp.y.push_back(it->second);
  }
  MVALIGN_RETURN_IF_ERROR(write_line_plot(dir / "eval_warp.png", "Warp against the truth", "video frame", "mocap time [s]", {true_warp, our_warp}));
  written.push_back("eval_warp.png");
  std::vector<double> ours_all, raw_all;
  const std::vector<double> ours_frames = frame_errors(truth, ours, &ours_all);
  std::vector<Series> over_time, within;
  Series o{"aligned", {}, {}, {200, 80, 30}};
  for (std::size_t i = 0; i < ours_frames.size(); ++i)
    if (std::isfinite(ours_frames[i])) o.x.push_back(static_cast<double>(truth.video_frame[i])), o.y.push_back(ours_frames[i]);
  over_time.push_back(o);
  within.push_back(within_d("aligned", ours_all, {200, 80, 30}));
  if (!raw.video_frame.empty()) {
    const std::vector<double> raw_frames = frame_errors(truth, raw, &raw_all);
    Series r{"detections", {}, {}, {180, 60, 200}};
    for (std::size_t i = 0; i < raw_frames.size(); ++i)
      if (std::isfinite(raw_frames[i])) r.x.push_back(static_cast<double>(truth.video_frame[i])), r.y.push_back(raw_frames[i]);
    over_time.insert(over_time.begin(), r);
    within.insert(within.begin(), within_d("detections", raw_all, {180, 60, 200}));
  }
  MVALIGN_RETURN_IF_ERROR(write_line_plot(dir / "eval_error_over_time.png", "Mean joint error against the truth", "video frame",
                                          "error [px]", over_time));
  written.push_back("eval_error_over_time.png");
  MVALIGN_RETURN_IF_ERROR(write_line_plot(dir / "eval_within_d.png", "Joints within d px of the truth", "d [px]", "joints [%]", within));
  written.push_back("eval_within_d.png");
  return written;
}

}  // namespace mvalign::app
