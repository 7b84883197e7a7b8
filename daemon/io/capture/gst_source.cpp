// `gst:PIPELINE`: any GStreamer pipeline that ends in our appsink (named "mvalign"; appended when
// the pipeline has none). Frames are mapped, not copied. Timestamps: a live source's buffer PTS
// plus the pipeline's base time is its capture time on the pipeline clock (CLOCK_MONOTONIC for
// GStreamer's system clock); a file's PTS is its presentation time (ClockSource MediaTime).
#include <gst/app/gstappsink.h>
#include <gst/gst.h>
#include <gst/video/video.h>

#include <cstdio>
#include <mutex>

#include "io/capture/frame_source.hpp"
#include "io/transport/publisher.hpp"

namespace mvalign::capture {
namespace {

constexpr const char* kSinkName = "mvalign";
// What the appsink takes when we add it: every raw format we publish, JPEG and Bayer. Anything
// else needs a `videoconvert` before it (the error says so).
constexpr const char* kSinkCaps =
    "video/x-raw,format=(string){BGR,RGB,GRAY8,YUY2,UYVY,NV12,I420}; image/jpeg; video/x-bayer,format=(string){rggb,bggr,grbg,gbrg}";

PixelFormat pixel_format_of(const GstStructure* s) {
  const std::string name = gst_structure_get_name(s);
  if (name == "image/jpeg") return PixelFormat::kJpeg;
  const char* f = gst_structure_get_string(s, "format");
  const std::string format = f ? f : "";
  if (name == "video/x-bayer") {
    if (format == "rggb") return PixelFormat::kBayerRggb8;
    if (format == "bggr") return PixelFormat::kBayerBggr8;
    if (format == "grbg") return PixelFormat::kBayerGrbg8;
    if (format == "gbrg") return PixelFormat::kBayerGbrg8;
    return PixelFormat::kUnknown;
  }
  if (format == "BGR") return PixelFormat::kBgr8;
  if (format == "RGB") return PixelFormat::kRgb8;
  if (format == "GRAY8") return PixelFormat::kGray8;
  if (format == "YUY2") return PixelFormat::kYuyv;
  if (format == "UYVY") return PixelFormat::kUyvy;
  if (format == "NV12") return PixelFormat::kNv12;
  if (format == "I420") return PixelFormat::kI420;
  return PixelFormat::kUnknown;
}

class GstSource final : public CountingSource {
 public:
  explicit GstSource(std::string pipeline) : description_(std::move(pipeline)) {}
  ~GstSource() override { close(); }

  Status open() override {
    static std::once_flag once;
    std::call_once(once, [] { gst_init(nullptr, nullptr); });
    close();
    const bool has_sink = description_.find(std::string("name=") + kSinkName) != std::string::npos;
    const std::string full = has_sink ? description_ : description_ + " ! appsink name=" + kSinkName;
    GError* err = nullptr;
    pipeline_ = gst_parse_launch(full.c_str(), &err);
    if (err) {
      Status st(ErrorCode::kInvalidArgument, "gst: pipeline '" + description_ + "': " + err->message);
      g_error_free(err);
      close();
      return st;
    }
    GstElement* sink = gst_bin_get_by_name(GST_BIN(pipeline_), kSinkName);
    if (!sink || !GST_IS_APP_SINK(sink)) {
      if (sink) gst_object_unref(sink);
      close();
      return invalid_argument("gst: pipeline '" + description_ + "': its element named '" + kSinkName + "' must be an appsink");
    }
    sink_ = GST_APP_SINK(sink);
    if (!has_sink) {
      GstCaps* caps = gst_caps_from_string(kSinkCaps);
      gst_app_sink_set_caps(sink_, caps);
      gst_caps_unref(caps);
    }
    // Not synchronised to the clock: frames come as soon as they exist. A few buffers queued; a
    // live source behind a full queue drops at the driver, and the frame numbers show it.
    g_object_set(sink_, "sync", FALSE, "max-buffers", 4u, "drop", FALSE, "emit-signals", FALSE, nullptr);
    const GstStateChangeReturn r = gst_element_set_state(pipeline_, GST_STATE_PAUSED);
    if (r == GST_STATE_CHANGE_FAILURE) return fail_start();
    live_ = r == GST_STATE_CHANGE_NO_PREROLL;
    if (gst_element_set_state(pipeline_, GST_STATE_PLAYING) == GST_STATE_CHANGE_FAILURE) return fail_start();
    // Wait for the start to settle: a missing file or a format nobody can negotiate fails here.
    if (gst_element_get_state(pipeline_, nullptr, nullptr, 10 * GST_SECOND) == GST_STATE_CHANGE_FAILURE) return fail_start();
    if (Status st = bus_error(); !st) {
      close();
      return st;
    }
    clock_ = clock_of_pipeline();
    end_ns_ = 0;
    return opened(Status::ok());
  }

  Result<Pull> next(double timeout_s, CapturedFrame* frame) override {
    release_sample();
    if (!pipeline_) return Status(ErrorCode::kFailedPrecondition, "gst: pipeline is not open");
    sample_ = gst_app_sink_try_pull_sample(sink_, static_cast<GstClockTime>(timeout_s * 1e9));
    if (!sample_) {
      MVALIGN_RETURN_IF_ERROR(bus_error());
      if (!gst_app_sink_is_eos(sink_)) return Pull::kTimeout;
      MVALIGN_RETURN_IF_ERROR(check_whole_file());
      return Pull::kEnd;
    }
    const std::int64_t arrival = transport::monotonic_ns();
    GstBuffer* buffer = gst_sample_get_buffer(sample_);
    GstCaps* caps = gst_sample_get_caps(sample_);
    if (!buffer || !caps) return Status(ErrorCode::kParse, "gst: a sample without a buffer or caps");
    const GstStructure* s = gst_caps_get_structure(caps, 0);
    *frame = CapturedFrame{};
    frame->format = pixel_format_of(s);
    int w = 0, h = 0;
    gst_structure_get_int(s, "width", &w);
    gst_structure_get_int(s, "height", &h);
    frame->width = static_cast<std::uint32_t>(w);
    frame->height = static_cast<std::uint32_t>(h);
    if (frame->format == PixelFormat::kUnknown) {
      gchar* text = gst_caps_to_string(caps);
      Status st(ErrorCode::kUnsupported, std::string("gst: pipeline '") + description_ + "' gives " + text + ": add videoconvert before the end");
      g_free(text);
      return st;
    }
    GstVideoInfo info;
    if (frame->format != PixelFormat::kJpeg && gst_video_info_from_caps(&info, caps)) frame->stride_bytes = static_cast<std::uint32_t>(GST_VIDEO_INFO_PLANE_STRIDE(&info, 0));
    if (!gst_buffer_map(buffer, &map_, GST_MAP_READ)) return Status(ErrorCode::kIo, "gst: cannot map a buffer");
    mapped_ = true;
    frame->pixels = {map_.data, map_.size};
    frame->arrival_t_ns = arrival;
    const GstClockTime pts = GST_BUFFER_PTS(buffer);
    if (GST_CLOCK_TIME_IS_VALID(pts)) {
      end_ns_ = pts + (GST_BUFFER_DURATION_IS_VALID(buffer) ? GST_BUFFER_DURATION(buffer) : 0);
      frame->exposure_t_ns = live_ ? static_cast<std::int64_t>(gst_element_get_base_time(pipeline_) + pts) : static_cast<std::int64_t>(pts);
      frame->clock = live_ ? clock_ : ClockSource::kMediaTime;
    }
    // Live sources number their buffers (v4l2src: the driver's sequence; videotestsrc: frames).
    if (live_ && GST_BUFFER_OFFSET_IS_VALID(buffer)) frame->device_frame_id = static_cast<std::int64_t>(GST_BUFFER_OFFSET(buffer));
    frame->dropped_before = delivered(frame->device_frame_id);
    return Pull::kFrame;
  }

  void close() override {
    release_sample();
    if (pipeline_) {
      gst_element_set_state(pipeline_, GST_STATE_NULL);
      gst_object_unref(pipeline_);
    }
    if (sink_) gst_object_unref(sink_);
    pipeline_ = nullptr;
    sink_ = nullptr;
  }

  bool live() const override { return live_; }
  std::string describe() const override { return "gst: " + description_ + (live_ ? " (live)" : " (file)"); }

 private:
  void release_sample() {
    if (mapped_) gst_buffer_unmap(gst_sample_get_buffer(sample_), &map_);
    mapped_ = false;
    if (sample_) gst_sample_unref(sample_);
    sample_ = nullptr;
  }

  // A file whose stream ends well before the duration its header states was cut short: GStreamer
  // ends such a file quietly, but the frames after the cut are missing.
  Status check_whole_file() {
    gint64 duration = 0;
    if (live_ || !gst_element_query_duration(pipeline_, GST_FORMAT_TIME, &duration) || duration <= 0) return Status::ok();
    const std::int64_t tolerance_ns = 100'000'000;  // a frame or two of rounding in the header
    if (static_cast<std::int64_t>(end_ns_) + tolerance_ns >= duration) return Status::ok();
    char what[160];
    std::snprintf(what, sizeof what, "ends at %.3f s of the %.3f s its header states: the file is cut short", end_ns_ * 1e-9, duration * 1e-9);
    return Status(ErrorCode::kParse, "gst: pipeline '" + description_ + "' " + what);
  }

  Status fail_start() {
    Status st = bus_error(GST_SECOND);  // the element's own error may follow the failed state change
    if (st) st = Status(ErrorCode::kFailedPrecondition, "gst: pipeline '" + description_ + "' failed to start");
    close();
    return st;
  }

  // The first error on the bus, naming the element that raised it; waits up to wait_ns for one.
  Status bus_error(GstClockTime wait_ns = 0) {
    if (!pipeline_) return Status::ok();
    GstBus* bus = gst_element_get_bus(pipeline_);
    Status st;
    for (GstMessage* m = gst_bus_timed_pop_filtered(bus, wait_ns, GST_MESSAGE_ERROR); m; m = gst_bus_pop_filtered(bus, GST_MESSAGE_ERROR)) {
      GError* err = nullptr;
      gchar* debug = nullptr;
      gst_message_parse_error(m, &err, &debug);
      if (st) {
        std::string what = std::string("gst: ") + GST_OBJECT_NAME(GST_MESSAGE_SRC(m)) + ": " + (err ? err->message : "error");
        if (debug && std::string(debug).find("not-negotiated") != std::string::npos)
          what += " (no format both ends take: the end must give one of " + std::string(kSinkCaps) + "; add videoconvert)";
        st = Status(ErrorCode::kIo, what + " in pipeline '" + description_ + "'");
      }
      if (err) g_error_free(err);
      g_free(debug);
      gst_message_unref(m);
    }
    gst_object_unref(bus);
    return st;
  }

  ClockSource clock_of_pipeline() {
    GstClock* clock = gst_pipeline_get_clock(GST_PIPELINE(pipeline_));
    ClockSource out = ClockSource::kUnknown;
    if (clock && GST_IS_SYSTEM_CLOCK(clock)) {
      GstClockType type = GST_CLOCK_TYPE_REALTIME;
      g_object_get(clock, "clock-type", &type, nullptr);
      out = type == GST_CLOCK_TYPE_MONOTONIC ? ClockSource::kHostMonotonic : type == GST_CLOCK_TYPE_REALTIME ? ClockSource::kHostRealtime : ClockSource::kUnknown;
    } else if (clock) {
      out = ClockSource::kDevice;  // a provider's clock (an audio card, a PTP clock ...)
    }
    if (clock) gst_object_unref(clock);
    return out;
  }

  std::string description_;
  GstElement* pipeline_ = nullptr;
  GstAppSink* sink_ = nullptr;
  GstSample* sample_ = nullptr;
  GstMapInfo map_{};
  bool mapped_ = false, live_ = false;
  GstClockTime end_ns_ = 0;  // the end of the newest frame's presentation [ns]
  ClockSource clock_ = ClockSource::kUnknown;
};

}  // namespace

Result<std::unique_ptr<FrameSource>> make_gst_source(const std::string& pipeline, const SourceOptions&) {
  return std::unique_ptr<FrameSource>(new GstSource(pipeline));
}

}  // namespace mvalign::capture
