// Capture cost per 1080p frame (`mvalign_capture_bench [FRAMES]`): a GStreamer test source
// through our FrameSource, then each way a frame is published (raw into an Envelope, JPEG, a
// half-size JPEG preview), against OpenCV's cv::VideoCapture reading the same pipeline
// (CAP_GSTREAMER, BGR), the usual way to take frames from GStreamer. One core's wall time.
#include <cstdio>
#include <cstdlib>
#include <opencv2/videoio.hpp>
#include <string>
#include <vector>

#include "bench_util.hpp"
#include "io/capture/frame_encoder.hpp"
#include "io/capture/frame_source.hpp"
#include "io/wire/envelope_codec.hpp"

using namespace mvalign;
using bench::Clock;
using bench::seconds_since;

namespace {

std::string pipeline(int frames, const char* format) {
  // Non-live, one colour pattern: the source costs little and the same for every reader.
  return "videotestsrc num-buffers=" + std::to_string(frames) + " pattern=ball ! video/x-raw,format=" + format + ",width=1920,height=1080,framerate=60/1";
}

struct Cost {
  double wall_ms = 0;  // per frame, source included (the source runs on its own thread)
  double work_ms = 0;  // per frame, on the calling thread: the publishing work alone
};

// Pulls `frames` frames and does `work` on each.
template <class Work>
Cost ours(int frames, const char* format, Work work) {
  auto source = capture::make_frame_source("gst:" + pipeline(frames, format), {});
  if (!source || !(*source)->open()) {
    std::fprintf(stderr, "cannot open the test pipeline\n");
    std::exit(1);
  }
  capture::CapturedFrame f;
  int n = 0;
  double work_s = 0;
  const Clock::time_point t0 = Clock::now();
  for (Result<capture::Pull> p = (*source)->next(5, &f); p && *p == capture::Pull::kFrame; p = (*source)->next(5, &f), ++n) {
    const Clock::time_point w0 = Clock::now();
    work(f);
    work_s += seconds_since(w0);
  }
  return {1e3 * seconds_since(t0) / std::max(n, 1), 1e3 * work_s / std::max(n, 1)};
}

double opencv_peer(int frames, const char* format) {
  cv::VideoCapture cap(pipeline(frames, format) + " ! videoconvert ! video/x-raw,format=BGR ! appsink", cv::CAP_GSTREAMER);
  if (!cap.isOpened()) return -1;
  cv::Mat image;
  int n = 0;
  const Clock::time_point t0 = Clock::now();
  while (cap.read(image)) ++n;
  return 1e3 * seconds_since(t0) / std::max(n, 1);
}

}  // namespace

int main(int argc, char** argv) {
  const int frames = argc > 1 ? std::atoi(argv[1]) : 300;
  std::size_t bytes = 0;
  auto envelope = [&](const capture::CapturedFrame& f, const capture::EncodedImage& image) {
    VideoFrame v{.width = image.width, .height = image.height, .pixel_format = image.format, .stride_bytes = image.stride_bytes, .camera_id = "cam0"};
    bytes += wire::encode_video({0, 0, ClockSource::kHostMonotonic, "cam0"}, v, image.bytes).size();
    (void)f;
  };
  capture::FrameEncoder raw({}), jpeg({.encoding = "jpeg"}), preview({.encoding = "jpeg", .scale = 0.5});
  const Cost pull = ours(frames, "BGR", [](const capture::CapturedFrame&) {});
  const Cost raw_bgr = ours(frames, "BGR", [&](const capture::CapturedFrame& f) { envelope(f, *raw.encode(f)); });
  const Cost raw_i420 = ours(frames, "I420", [&](const capture::CapturedFrame& f) { envelope(f, *raw.encode(f)); });
  const Cost jpeg_bgr = ours(frames, "BGR", [&](const capture::CapturedFrame& f) { envelope(f, *jpeg.encode(f)); });
  const Cost jpeg_i420 = ours(frames, "I420", [&](const capture::CapturedFrame& f) { envelope(f, *jpeg.encode(f)); });
  const Cost preview_bgr = ours(frames, "BGR", [&](const capture::CapturedFrame& f) { envelope(f, *preview.encode(f)); });
  const double peer = opencv_peer(frames, "BGR");
  std::printf("capture, 1920x1080, %d frames each: ms per frame, the work on the publishing thread (and wall time with the test source)\n", frames);
  auto row = [](const char* what, const Cost& c) { std::printf("  %-40s %7.2f   (%6.2f)\n", what, c.work_ms, c.wall_ms); };
  row("ours: pull BGR, mapped", pull);
  row("ours: BGR raw into an Envelope", raw_bgr);
  row("ours: I420 raw into an Envelope", raw_i420);
  row("ours: BGR to a JPEG q90 Envelope", jpeg_bgr);
  row("ours: I420 to a JPEG q90 Envelope", jpeg_i420);
  row("ours: BGR to a half-size JPEG preview", preview_bgr);
  std::printf("  peer: cv::VideoCapture(CAP_GSTREAMER).read BGR, wall %.2f ms a frame; ours pulling BGR: %.2f ms (%.2f x)\n", peer, pull.wall_ms, pull.wall_ms / peer);
  std::printf("  (%zu bytes of Envelopes; peak RSS %.0f MB)\n", bytes, bench::peak_rss_mb());
  return 0;
}
