// Capture sources on what exists here: GStreamer (videotestsrc, files written by OpenCV, the real
// Pose2Sim videos), Aravis' in-process fake camera, V4L2's timestamp and sequence logic on buffer
// metadata; the frame encoder's conversions; and every bad input named.
#include <gtest/gtest.h>

#include <linux/videodev2.h>

#include <filesystem>
#include <fstream>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>

#include "io/capture/frame_encoder.hpp"
#include "io/capture/frame_source.hpp"
#include "io/capture/v4l2_timing.hpp"

namespace mvalign::capture {
namespace {

namespace fs = std::filesystem;

struct Pulled {
  std::vector<CapturedFrame> frames;  // pixels not kept
  bool ended = false;
};

Pulled pull_all(FrameSource& s, int at_most = 100000) {
  Pulled out;
  for (int i = 0; i < at_most; ++i) {
    CapturedFrame f;
    Result<Pull> p = s.next(5.0, &f);
    EXPECT_TRUE(p) << p.status().message();
    if (!p || *p == Pull::kTimeout) break;
    if (*p == Pull::kEnd) {
      out.ended = true;
      break;
    }
    f.pixels = {};
    out.frames.push_back(f);
  }
  return out;
}

std::unique_ptr<FrameSource> opened(const std::string& spec, const SourceOptions& o = {}) {
  Result<std::unique_ptr<FrameSource>> s = make_frame_source(spec, o);
  EXPECT_TRUE(s) << s.status().message();
  if (!s) return nullptr;
  Status st = (*s)->open();
  EXPECT_TRUE(st) << st.message();
  return st ? std::move(*s) : nullptr;
}

// ---- V4L2: timestamps and sequence numbers from buffer metadata -----------------------------

TEST(V4l2Timing, StartOfExposureEndOfFrameAndCopiedStamps) {
  const std::int64_t t = 5'000'000'000;
  V4l2Exposure soe = v4l2_exposure({V4L2_BUF_FLAG_TIMESTAMP_MONOTONIC | V4L2_BUF_FLAG_TSTAMP_SRC_SOE, t, 0}, 33'333'333);
  ASSERT_TRUE(soe.start_t_ns);
  EXPECT_EQ(*soe.start_t_ns, t);
  EXPECT_EQ(soe.clock, ClockSource::kHostMonotonic);
  EXPECT_FALSE(soe.from_end_of_frame);
  V4l2Exposure eof = v4l2_exposure({V4L2_BUF_FLAG_TIMESTAMP_MONOTONIC | V4L2_BUF_FLAG_TSTAMP_SRC_EOF, t, 0}, 33'333'333);
  ASSERT_TRUE(eof.start_t_ns);
  EXPECT_EQ(*eof.start_t_ns, t - 33'333'333);
  EXPECT_TRUE(eof.from_end_of_frame);
  EXPECT_FALSE(v4l2_exposure({V4L2_BUF_FLAG_TIMESTAMP_COPY, t, 0}, 0).start_t_ns);
  EXPECT_FALSE(v4l2_exposure({V4L2_BUF_FLAG_TIMESTAMP_UNKNOWN, t, 0}, 0).start_t_ns);
  EXPECT_FALSE(v4l2_exposure({V4L2_BUF_FLAG_TIMESTAMP_MONOTONIC, 0, 0}, 0).start_t_ns);  // a driver that stamps nothing
}

// The metadata a UVC webcam gives at 30 fps (flags MAPPED | DONE | TIMESTAMP_MONOTONIC, stamps at
// the end of the frame), written by hand after the V4L2 specification with two frames the driver
// dropped (sequence 3 and 4) and a restarted stream (STREAMOFF / STREAMON: sequence back to 0).
TEST(V4l2Timing, AWebcamTraceGivesItsDropsAndExposures) {
  const std::uint32_t flags = V4L2_BUF_FLAG_MAPPED | V4L2_BUF_FLAG_DONE | V4L2_BUF_FLAG_TIMESTAMP_MONOTONIC;
  const std::vector<V4l2BufferMeta> trace = {
      {flags, 1'000'033'000, 0}, {flags, 1'033'366'000, 1}, {flags, 1'066'700'000, 2},
      {flags, 1'166'700'000, 5}, {flags, 1'200'033'000, 6}, {flags, 9'000'000'000, 0}, {flags, 9'033'333'000, 1}};
  FrameSequence seq;
  std::vector<std::uint32_t> lost;
  std::int64_t previous = 0;
  for (const V4l2BufferMeta& m : trace) {
    lost.push_back(seq.on(m.sequence));
    V4l2Exposure e = v4l2_exposure(m, 33'333'333);
    ASSERT_TRUE(e.start_t_ns);
    EXPECT_GT(*e.start_t_ns, previous);
    previous = *e.start_t_ns;
  }
  EXPECT_EQ(lost, (std::vector<std::uint32_t>{0, 0, 0, 2, 0, 0, 0}));
  EXPECT_EQ(seq.lost(), 2u);
}

TEST(FrameSequence, GigEBlockIdsWrapWithoutALoss) {
  FrameSequence gige(65535);
  EXPECT_EQ(gige.on(65534), 0u);
  EXPECT_EQ(gige.on(65535), 0u);
  EXPECT_EQ(gige.on(1), 0u);   // after 65535 comes 1: block id 0 is never used
  EXPECT_EQ(gige.on(4), 2u);
  FrameSequence across(65535);
  EXPECT_EQ(across.on(65533), 0u);
  EXPECT_EQ(across.on(2), 3u);  // 65534, 65535 and 1 lost across the wrap
  EXPECT_EQ(gige.lost() + across.lost(), 5u);
  FrameSequence plain;
  EXPECT_EQ(plain.on(100), 0u);
  EXPECT_EQ(plain.on(3), 0u);  // a restarted counter: no loss counted
  EXPECT_EQ(plain.on(5), 1u);
}

TEST(V4l2Source, StreamsFromADeviceWhereOneExists) {
  if (!fs::exists("/dev/video0")) GTEST_SKIP() << "no V4L2 device (/dev/video0) on this machine";
  std::unique_ptr<FrameSource> s = opened("v4l2:/dev/video0");
  ASSERT_TRUE(s);
  Pulled p = pull_all(*s, 30);
  ASSERT_FALSE(p.frames.empty());
  for (std::size_t i = 1; i < p.frames.size(); ++i) EXPECT_GT(p.frames[i].device_frame_id, p.frames[i - 1].device_frame_id);
}

TEST(V4l2Source, NamesAMissingDevice) {
  Result<std::unique_ptr<FrameSource>> s = make_frame_source("v4l2:/dev/video-not-there", {});
  ASSERT_TRUE(s);
  Status st = (*s)->open();
  ASSERT_FALSE(st);
  EXPECT_NE(st.message().find("/dev/video-not-there"), std::string::npos) << st.message();
}

// ---- GStreamer -------------------------------------------------------------------------------

TEST(GstSource, LiveTestSourceCountsFramesOnTheMonotonicClock) {
  std::unique_ptr<FrameSource> s = opened("gst:videotestsrc is-live=true num-buffers=30 ! video/x-raw,format=BGR,width=64,height=48,framerate=60/1");
  ASSERT_TRUE(s);
  EXPECT_TRUE(s->live());
  Pulled p = pull_all(*s);
  EXPECT_TRUE(p.ended);
  ASSERT_EQ(p.frames.size(), 30u);
  for (std::size_t i = 0; i < p.frames.size(); ++i) {
    const CapturedFrame& f = p.frames[i];
    EXPECT_EQ(f.device_frame_id, static_cast<std::int64_t>(i));
    EXPECT_EQ(f.format, PixelFormat::kBgr8);
    EXPECT_EQ(f.width, 64u);
    EXPECT_EQ(f.clock, ClockSource::kHostMonotonic);
    ASSERT_TRUE(f.exposure_t_ns);
    EXPECT_LE(*f.exposure_t_ns, f.arrival_t_ns);  // captured before it arrived, on the same clock
    EXPECT_LT(f.arrival_t_ns - *f.exposure_t_ns, 1'000'000'000);
    if (i > 0) {
      EXPECT_NEAR(*f.exposure_t_ns - *p.frames[i - 1].exposure_t_ns, 16'666'667, 1'000'000);
    }
  }
  EXPECT_EQ(s->counters().delivered, 30u);
  EXPECT_EQ(s->counters().dropped, 0u);
}

// A file written here (MJPEG AVI, 25 frames at 30 fps): through filesrc, every frame, with the
// presentation times the file gives (OpenCV reads the same file for the reference).
TEST(GstSource, FileFramesAndTimesAreTheFilesOwn) {
  const fs::path path = fs::temp_directory_path() / "mvalign_capture_test.avi";
  {
    cv::VideoWriter w(path.string(), cv::VideoWriter::fourcc('M', 'J', 'P', 'G'), 30, cv::Size(96, 64));
    ASSERT_TRUE(w.isOpened());
    for (int i = 0; i < 25; ++i) w.write(cv::Mat(64, 96, CV_8UC3, cv::Scalar(i * 10, 0, 255 - i * 10)));
  }
  cv::VideoCapture reference(path.string());
  const int file_frames = static_cast<int>(reference.get(cv::CAP_PROP_FRAME_COUNT));
  std::unique_ptr<FrameSource> s = opened("gst:filesrc location=" + path.string() + " ! decodebin ! videoconvert");
  ASSERT_TRUE(s);
  EXPECT_FALSE(s->live());
  Pulled p = pull_all(*s);
  EXPECT_TRUE(p.ended);
  EXPECT_EQ(static_cast<int>(p.frames.size()), file_frames);
  ASSERT_EQ(p.frames.size(), 25u);
  for (std::size_t i = 0; i < p.frames.size(); ++i) {
    ASSERT_TRUE(p.frames[i].exposure_t_ns);
    EXPECT_EQ(p.frames[i].clock, ClockSource::kMediaTime);
    EXPECT_NEAR(*p.frames[i].exposure_t_ns * 1e-9, i / 30.0, 1e-6) << "frame " << i;
  }
  fs::remove(path);
}

TEST(GstSource, RealPose2SimVideosFrameByFrame) {
  const fs::path dir = fs::path(MVALIGN_SHARED_DATA) / "video" / "pose2sim_single" / "videos";
  if (!fs::exists(dir)) GTEST_SKIP() << "real data not found: " << dir << " (../shared/data is beside the checkout in CI)";
  for (const char* cam : {"cam01.mp4", "cam04.mp4"}) {
    SCOPED_TRACE(cam);
    std::unique_ptr<FrameSource> s = opened("gst:filesrc location=" + (dir / cam).string() + " ! decodebin");
    ASSERT_TRUE(s);
    Pulled p = pull_all(*s);
    EXPECT_TRUE(p.ended);
    ASSERT_EQ(p.frames.size(), 100u) << "the clip has 100 frames";
    EXPECT_TRUE(p.frames[0].width == 1088u || p.frames[0].width == 1080u) << p.frames[0].width;  // the cameras differ
    EXPECT_EQ(p.frames[0].height, 1920u);
    // The files' first presentation time is two frames in (an H.264 stream with B-frames and no
    // edit list); from there every frame is 1/60 s on.
    const double first_s = *p.frames[0].exposure_t_ns * 1e-9;
    EXPECT_LT(first_s, 0.1);
    for (std::size_t i = 0; i < p.frames.size(); ++i) EXPECT_NEAR(*p.frames[i].exposure_t_ns * 1e-9 - first_s, i / 60.0, 1e-4) << "frame " << i;
  }
}

Status open_error(const std::string& spec, const SourceOptions& o = {}) {
  Result<std::unique_ptr<FrameSource>> s = make_frame_source(spec, o);
  if (!s) return s.status();
  return (*s)->open();
}

TEST(GstSource, BadPipelinesAreNamed) {
  Status missing = open_error("gst:filesrc location=/no/such/clip.mp4 ! decodebin");
  ASSERT_FALSE(missing);
  EXPECT_NE(missing.message().find("filesrc"), std::string::npos) << missing.message();
  EXPECT_NE(missing.message().find("/no/such/clip.mp4"), std::string::npos) << missing.message();
  Status element = open_error("gst:videotestsrc ! nosuchelement");
  ASSERT_FALSE(element);
  EXPECT_NE(element.message().find("nosuchelement"), std::string::npos) << element.message();
  // A pixel format the sink does not take: named, with the way out.
  Status format = open_error("gst:videotestsrc num-buffers=3 ! video/x-raw,format=RGBA");
  ASSERT_FALSE(format);
  EXPECT_NE(format.message().find("videoconvert"), std::string::npos) << format.message();
  // A file that is not a video.
  const fs::path text = fs::temp_directory_path() / "mvalign_not_a_video.mp4";
  std::ofstream(text) << "this is not a video\n";
  Status not_video = open_error("gst:filesrc location=" + text.string() + " ! decodebin");
  ASSERT_FALSE(not_video);
  EXPECT_NE(not_video.message().find(text.string()), std::string::npos) << not_video.message();
  fs::remove(text);
  Status kind = open_error("usb:camera");
  ASSERT_FALSE(kind);
  EXPECT_NE(kind.message().find("unknown kind 'usb'"), std::string::npos) << kind.message();
}

// ---- Aravis: the in-process fake camera --------------------------------------------------------

TEST(AravisSource, FakeCameraFeaturesReadBackAndFramesInOrder) {
  SourceOptions o;
  o.frame_rate_hz = 50;
  o.features = {"Width=160", "Height=120"};
  std::unique_ptr<FrameSource> s = opened("aravis:Fake_1", o);
  ASSERT_TRUE(s);
  EXPECT_NE(s->describe().find("160x120"), std::string::npos) << s->describe();
  EXPECT_NE(s->describe().find("AcquisitionFrameRate=50"), std::string::npos) << s->describe();
  Pulled p = pull_all(*s, 20);
  ASSERT_EQ(p.frames.size(), 20u);
  for (std::size_t i = 0; i < p.frames.size(); ++i) {
    const CapturedFrame& f = p.frames[i];
    EXPECT_EQ(f.width, 160u);
    EXPECT_EQ(f.height, 120u);
    EXPECT_EQ(f.format, PixelFormat::kGray8);
    EXPECT_EQ(f.clock, ClockSource::kDevice);
    if (i > 0) {
      EXPECT_EQ(f.device_frame_id, p.frames[i - 1].device_frame_id + 1);
      EXPECT_GT(*f.exposure_t_ns, *p.frames[i - 1].exposure_t_ns);
    }
  }
  EXPECT_EQ(s->counters().dropped, 0u);
}

TEST(AravisSource, BadNamesFeaturesAndFormatsAreNamed) {
  Status name = open_error("aravis:No-Such-Camera");
  ASSERT_FALSE(name);
  EXPECT_NE(name.message().find("No-Such-Camera"), std::string::npos) << name.message();
  SourceOptions feature;
  feature.features = {"NoSuchFeature=3"};
  Status f = open_error("aravis:Fake_1", feature);
  ASSERT_FALSE(f);
  EXPECT_NE(f.message().find("NoSuchFeature"), std::string::npos) << f.message();
  SourceOptions format;
  format.pixel_format = "NoSuchFormat12";
  Status pf = open_error("aravis:Fake_1", format);
  ASSERT_FALSE(pf);
  EXPECT_NE(pf.message().find("NoSuchFormat12"), std::string::npos) << pf.message();
}

// ---- The encoder ---------------------------------------------------------------------------------

CapturedFrame frame_of(const cv::Mat& m, PixelFormat f) {
  CapturedFrame c;
  c.width = static_cast<std::uint32_t>(m.cols);
  c.height = static_cast<std::uint32_t>(m.rows);
  c.stride_bytes = static_cast<std::uint32_t>(m.step[0]);
  c.format = f;
  c.pixels = {m.data, m.total() * m.elemSize()};
  return c;
}

TEST(FrameEncoder, RawPassesThroughJpegAndScaleConvert) {
  cv::Mat bgr(48, 64, CV_8UC3, cv::Scalar(200, 100, 50));
  FrameEncoder raw({});
  Result<EncodedImage> same = raw.encode(frame_of(bgr, PixelFormat::kBgr8));
  ASSERT_TRUE(same);
  EXPECT_EQ(same->bytes.data(), bgr.data);  // no copy
  FrameEncoder jpeg({.encoding = "jpeg", .jpeg_quality = 95, .scale = 0.5});
  Result<EncodedImage> j = jpeg.encode(frame_of(bgr, PixelFormat::kBgr8));
  ASSERT_TRUE(j);
  EXPECT_EQ(j->format, PixelFormat::kJpeg);
  EXPECT_EQ(j->width, 32u);
  cv::Mat back = cv::imdecode(cv::Mat(1, static_cast<int>(j->bytes.size()), CV_8U, const_cast<std::uint8_t*>(j->bytes.data())), cv::IMREAD_COLOR);
  ASSERT_EQ(back.cols, 32);
  EXPECT_NEAR(back.at<cv::Vec3b>(10, 10)[0], 200, 4);
  EXPECT_NEAR(back.at<cv::Vec3b>(10, 10)[2], 50, 4);
}

TEST(FrameEncoder, BayerAndYuvBecomeTheRightColours) {
  // A red scene on an RGGB sensor: the red sites bright, the others dark.
  cv::Mat bayer(32, 32, CV_8UC1, cv::Scalar(0));
  for (int y = 0; y < 32; y += 2)
    for (int x = 0; x < 32; x += 2) bayer.at<std::uint8_t>(y, x) = 220;
  cv::Mat bgr;
  ASSERT_TRUE(to_bgr(frame_of(bayer, PixelFormat::kBayerRggb8), &bgr));
  const cv::Vec3b px = bgr.at<cv::Vec3b>(16, 16);
  EXPECT_GT(px[2], 150);  // red
  EXPECT_LT(px[0], 40);
  // YUYV of mid grey.
  cv::Mat yuyv(8, 8, CV_8UC2, cv::Scalar(128, 128));
  ASSERT_TRUE(to_bgr(frame_of(yuyv, PixelFormat::kYuyv), &bgr));
  EXPECT_NEAR(bgr.at<cv::Vec3b>(4, 4)[1], 128, 3);
  // Too few bytes for the size: named.
  CapturedFrame short_frame = frame_of(yuyv, PixelFormat::kBgr8);  // 2 bytes a pixel, read as 3
  Status stride = to_bgr(short_frame, &bgr);
  ASSERT_FALSE(stride);
  EXPECT_NE(stride.message().find("rows of 16 bytes"), std::string::npos) << stride.message();
  short_frame.stride_bytes = 0;
  Status st = to_bgr(short_frame, &bgr);
  ASSERT_FALSE(st);
  EXPECT_NE(st.message().find("8x8"), std::string::npos) << st.message();
  EXPECT_FALSE(EncodeOptions{.encoding = "png"}.check());
}

}  // namespace
}  // namespace mvalign::capture
