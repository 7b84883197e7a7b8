#include "app/overlay_video.hpp"

#include <cmath>

#include <map>
#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>

namespace mvalign::app {
namespace {

void draw_skeleton(cv::Mat& img, const std::array<Eigen::Vector2d, kJointCount>& p, const std::array<bool, kJointCount>& ok,
                   const cv::Scalar& colour, int thickness) {
  for (const auto& [a, b] : kBones) {
    const auto ia = static_cast<std::size_t>(index(a)), ib = static_cast<std::size_t>(index(b));
    if (!ok[ia] || !ok[ib]) continue;
    cv::line(img, cv::Point2d(p[ia].x(), p[ia].y()), cv::Point2d(p[ib].x(), p[ib].y()), colour, thickness, cv::LINE_AA);
  }
  for (int j = 0; j < kJointCount; ++j)
    if (ok[static_cast<std::size_t>(j)])
      cv::circle(img, cv::Point2d(p[static_cast<std::size_t>(j)].x(), p[static_cast<std::size_t>(j)].y()), thickness + 1, colour, cv::FILLED, cv::LINE_AA);
}

std::array<Eigen::Vector2d, kJointCount> row_points(const KeypointSequence& k, int r, std::array<bool, kJointCount>* ok) {
  std::array<Eigen::Vector2d, kJointCount> p;
  for (int j = 0; j < kJointCount; ++j) {
    const Keypoint2& q = k.keypoints[KeypointSequence::at(r, joint_at(j))];
    (*ok)[static_cast<std::size_t>(j)] = q.confidence > 0;
    p[static_cast<std::size_t>(j)] = {q.x_px, q.y_px};
  }
  return p;
}

// H.264 in MP4 (through OpenCV's FFmpeg backend) for .mp4, Motion JPEG for .avi.
Status open_writer(cv::VideoWriter* writer, const std::filesystem::path& out, double fps, cv::Size size) {
  const std::string ext = out.extension().string();
  if (ext == ".mp4") {
    if (writer->open(out.string(), cv::CAP_FFMPEG, cv::VideoWriter::fourcc('a', 'v', 'c', '1'), fps, size)) return Status::ok();
    return Status(ErrorCode::kIo, out.string() + ": cannot write H.264 MP4 here (no encoder in OpenCV's FFmpeg); an .avi path writes Motion JPEG");
  }
  if (ext == ".avi") {
    if (writer->open(out.string(), cv::VideoWriter::fourcc('M', 'J', 'P', 'G'), fps, size)) return Status::ok();
    return Status(ErrorCode::kIo, out.string() + ": cannot write the video");
  }
  return invalid_argument(out.string() + ": the video must be .mp4 (H.264) or .avi (Motion JPEG)");
}

}  // namespace

Result<double> video_frame_rate(const std::filesystem::path& video) {
  try {
    cv::VideoCapture in(video.string());
    if (!in.isOpened()) return Status(ErrorCode::kNotFound, video.string() + ": cannot open the video");
    const double fps = in.get(cv::CAP_PROP_FPS);
    return fps > 0 && std::isfinite(fps) ? fps : 0.0;
  } catch (const cv::Exception& e) {
    return Status(ErrorCode::kIo, video.string() + ": " + e.msg);
  }
}

Result<int> write_overlay_video(const std::filesystem::path& video, const AlignmentRecord& rec, const KeypointSequence& det,
                                const std::filesystem::path& out) {
  try {
    cv::VideoCapture in(video.string());
    if (!in.isOpened()) return Status(ErrorCode::kNotFound, video.string() + ": cannot open the video");
    const double fps = in.get(cv::CAP_PROP_FPS) > 0 ? in.get(cv::CAP_PROP_FPS) : 30.0;
    std::map<std::int64_t, std::size_t> aligned, detected;
    for (std::size_t i = 0; i < rec.frames.size(); ++i) aligned[rec.frames[i].video_frame] = i;
    for (int r = 0; r < det.frame_count(); ++r) detected[det.frame_index[static_cast<std::size_t>(r)]] = static_cast<std::size_t>(r);
    cv::VideoWriter writer;
    cv::Mat frame;
    int written = 0;
    for (std::int64_t index = 0; in.read(frame); ++index) {
      if (!writer.isOpened()) MVALIGN_RETURN_IF_ERROR(open_writer(&writer, out, fps, frame.size()));
      if (auto d = detected.find(index); d != detected.end()) {
        std::array<bool, kJointCount> ok;
        const auto p = row_points(det, static_cast<int>(d->second), &ok);
        for (int j = 0; j < kJointCount; ++j)
          if (ok[static_cast<std::size_t>(j)])
            cv::circle(frame, cv::Point2d(p[static_cast<std::size_t>(j)].x(), p[static_cast<std::size_t>(j)].y()), 5, cv::Scalar(200, 60, 220), 2, cv::LINE_AA);
      }
      if (auto a = aligned.find(index); a != aligned.end()) {
        const FrameAlignment& f = rec.frames[a->second];
        std::array<bool, kJointCount> ok;
        for (int j = 0; j < kJointCount; ++j) ok[static_cast<std::size_t>(j)] = f.projected_px[static_cast<std::size_t>(j)].allFinite();
        draw_skeleton(frame, f.projected_px, ok, cv::Scalar(220, 120, 30), 2);
        char label[96];
        std::snprintf(label, sizeof label, "video %lld  mocap %.3f s", static_cast<long long>(index), f.mocap_time_s);
        cv::putText(frame, label, {12, 28}, cv::FONT_HERSHEY_SIMPLEX, 0.7, cv::Scalar(30, 30, 30), 2, cv::LINE_AA);
      }
      writer.write(frame);
      ++written;
    }
    if (written == 0) return Status(ErrorCode::kParse, video.string() + ": no frames could be read");
    return written;
  } catch (const cv::Exception& e) {
    return Status(ErrorCode::kIo, video.string() + ": " + e.msg);
  }
}

Status write_skeleton_video(const KeypointSequence& joints, int width_px, int height_px, double rate_hz, const std::filesystem::path& out) {
  try {
    cv::VideoWriter writer;
    MVALIGN_RETURN_IF_ERROR(open_writer(&writer, out, rate_hz, cv::Size(width_px, height_px)));
    cv::Mat frame(height_px, width_px, CV_8UC3);
    for (int r = 0; r < joints.frame_count(); ++r) {
      frame.setTo(cv::Scalar(236, 232, 226));
      cv::line(frame, {0, height_px * 3 / 4}, {width_px, height_px * 3 / 4}, cv::Scalar(200, 196, 190), 2);
      std::array<bool, kJointCount> ok;
      const auto p = row_points(joints, r, &ok);
      draw_skeleton(frame, p, ok, cv::Scalar(90, 90, 90), 6);
      writer.write(frame);
    }
    return Status::ok();
  } catch (const cv::Exception& e) {
    return Status(ErrorCode::kIo, out.string() + ": " + e.msg);
  }
}

}  // namespace mvalign::app
