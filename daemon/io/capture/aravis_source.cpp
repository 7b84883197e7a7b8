// `aravis:CAMERA`: GenICam cameras (GigE Vision, USB3 Vision) through Aravis, with the settings a
// studio needs (pixel format, frame rate, exposure, trigger source for the sync box, any further
// feature, each read back), the device's frame ids and timestamps, and the stream's counts of
// failed buffers and resent / missing packets. Names starting "Fake_" open Aravis' in-process fake
// camera (tests); "Aravis-Fake-GV01" is its loopback GigE Vision fake (arv-fake-gv-camera-0.8).
#include <arv.h>

#include <atomic>
#include <cstdlib>
#include <sstream>

#include "io/capture/frame_source.hpp"
#include "io/transport/publisher.hpp"

namespace mvalign::capture {
namespace {

PixelFormat pixel_format_of(ArvPixelFormat f) {
  switch (f) {
    case ARV_PIXEL_FORMAT_MONO_8: return PixelFormat::kGray8;
    case ARV_PIXEL_FORMAT_BAYER_RG_8: return PixelFormat::kBayerRggb8;
    case ARV_PIXEL_FORMAT_BAYER_BG_8: return PixelFormat::kBayerBggr8;
    case ARV_PIXEL_FORMAT_BAYER_GR_8: return PixelFormat::kBayerGrbg8;
    case ARV_PIXEL_FORMAT_BAYER_GB_8: return PixelFormat::kBayerGbrg8;
    case ARV_PIXEL_FORMAT_RGB_8_PACKED: return PixelFormat::kRgb8;
    case ARV_PIXEL_FORMAT_BGR_8_PACKED: return PixelFormat::kBgr8;
    case ARV_PIXEL_FORMAT_YUV_422_PACKED: return PixelFormat::kUyvy;
    case ARV_PIXEL_FORMAT_YUV_422_YUYV_PACKED: return PixelFormat::kYuyv;
    default: return PixelFormat::kUnknown;
  }
}

// A GError as a Status naming what was being done; frees it.
Status take_error(GError* err, const std::string& what) {
  if (!err) return Status::ok();
  Status st(ErrorCode::kIo, what + ": " + err->message);
  g_error_free(err);
  return st;
}

// Two feature values agree: equal as text, or as numbers ("30" and "30.000000").
bool same_value(const std::string& a, const std::string& b) {
  if (a == b) return true;
  char *ea = nullptr, *eb = nullptr;
  const double x = std::strtod(a.c_str(), &ea), y = std::strtod(b.c_str(), &eb);
  return ea != a.c_str() && *ea == 0 && eb != b.c_str() && *eb == 0 && std::abs(x - y) <= 1e-6 * std::max(1.0, std::abs(x));
}

class AravisSource final : public CountingSource {
 public:
  // GigE Vision 1.x block ids are 16 bits (a USB3 or GEV 2 camera's never wrap in practice).
  AravisSource(std::string name, SourceOptions o) : CountingSource(65535), name_(std::move(name)), options_(std::move(o)) {}
  ~AravisSource() override { close(); }

  Status open() override {
    close();
    if (name_.rfind("Fake", 0) == 0) arv_enable_interface("Fake");
    GError* err = nullptr;
    camera_ = arv_camera_new(name_.c_str(), &err);
    if (!camera_) {
      Status st = err ? take_error(err, "aravis: camera '" + name_ + "'") : Status(ErrorCode::kNotFound, "aravis: no camera '" + name_ + "'");
      return Status(ErrorCode::kNotFound, st.message() + " (arv-tool-0.8 lists the cameras it sees)");
    }
    ArvDevice* device = arv_camera_get_device(camera_);
    lost_ = false;
    lost_handler_ = g_signal_connect(device, "control-lost", G_CALLBACK(+[](ArvDevice*, gpointer self) { static_cast<AravisSource*>(self)->lost_ = true; }), this);
    Status st = configure(device);
    if (st) st = start_stream();
    return opened(st);
  }

  Result<Pull> next(double timeout_s, CapturedFrame* frame) override {
    requeue();
    if (!stream_) return Status(ErrorCode::kFailedPrecondition, "aravis: camera '" + name_ + "' is not open");
    const std::int64_t until = transport::monotonic_ns() + static_cast<std::int64_t>(timeout_s * 1e9);
    for (;;) {
      if (lost_) return Status(ErrorCode::kIo, "aravis: camera '" + name_ + "' lost (no reply to its heartbeat)");
      const std::int64_t left_us = (until - transport::monotonic_ns()) / 1000;
      if (left_us <= 0) return Pull::kTimeout;
      buffer_ = arv_stream_timeout_pop_buffer(stream_, static_cast<guint64>(std::min<std::int64_t>(left_us, 200'000)));
      if (!buffer_) continue;
      if (arv_buffer_get_status(buffer_) == ARV_BUFFER_STATUS_SUCCESS) break;
      requeue();  // incomplete: its frame id will show as a gap
    }
    const std::int64_t arrival = transport::monotonic_ns();
    *frame = CapturedFrame{};
    frame->format = pixel_format_of(arv_buffer_get_image_pixel_format(buffer_));
    if (frame->format == PixelFormat::kUnknown) {
      char hex[16];
      std::snprintf(hex, sizeof hex, "0x%08x", arv_buffer_get_image_pixel_format(buffer_));
      return Status(ErrorCode::kUnsupported, "aravis: camera '" + name_ + "' sends pixel format " + hex +
                                                 ": set capture.aravis.pixel_format to Mono8, a Bayer 8-bit, RGB8, BGR8 or YUV422");
    }
    frame->width = static_cast<std::uint32_t>(arv_buffer_get_image_width(buffer_));
    frame->height = static_cast<std::uint32_t>(arv_buffer_get_image_height(buffer_));
    std::size_t size = 0;
    const void* data = arv_buffer_get_image_data(buffer_, &size);
    frame->pixels = {static_cast<const std::uint8_t*>(data), size};
    frame->stride_bytes = static_cast<std::uint32_t>(size / std::max<std::uint32_t>(frame->height, 1));
    frame->device_frame_id = static_cast<std::int64_t>(arv_buffer_get_frame_id(buffer_));
    frame->dropped_before = delivered(frame->device_frame_id);
    const guint64 device_ns = arv_buffer_get_timestamp(buffer_);
    if (device_ns != 0) {
      frame->exposure_t_ns = static_cast<std::int64_t>(device_ns);
      frame->clock = ClockSource::kDevice;
    }
    frame->arrival_t_ns = arrival;
    return Pull::kFrame;
  }

  void close() override {
    requeue();
    if (camera_ && stream_) arv_camera_stop_acquisition(camera_, nullptr);
    if (stream_) {
      const SourceCounters now = counters();  // this stream's packet counts carry over a reopen
      counters_.resent_packets = now.resent_packets;
      counters_.missing_packets = now.missing_packets;
      g_object_unref(stream_);
    }
    if (camera_) {
      if (lost_handler_) g_signal_handler_disconnect(arv_camera_get_device(camera_), lost_handler_);
      g_object_unref(camera_);
    }
    stream_ = nullptr;
    camera_ = nullptr;
    lost_handler_ = 0;
  }

  // With the open stream's packet counts added to those of the streams before a reopen. (Failed
  // and missed buffers leave gaps in the frame ids: delivered() counts them as lost frames.)
  SourceCounters counters() const override {
    SourceCounters c = counters_;
    guint64 resent = 0, missing = 0;
    if (stream_ && ARV_IS_GV_STREAM(stream_)) arv_gv_stream_get_statistics(ARV_GV_STREAM(stream_), &resent, &missing);
    c.resent_packets += resent;
    c.missing_packets += missing;
    return c;
  }
  bool live() const override { return true; }
  std::string describe() const override { return "aravis: " + name_ + (settings_.empty() ? "" : " (" + settings_ + ")"); }

 private:
  // Each setting in turn, read back: the description shows what the camera took.
  Status configure(ArvDevice* device) {
    GError* err = nullptr;
    std::ostringstream took;
    if (!options_.pixel_format.empty()) {
      arv_camera_set_pixel_format_from_string(camera_, options_.pixel_format.c_str(), &err);
      MVALIGN_RETURN_IF_ERROR(take_error(err, "aravis: " + name_ + ": PixelFormat=" + options_.pixel_format));
    }
    if (options_.trigger.empty()) {
      arv_camera_clear_triggers(camera_, &err);  // free-running
      if (err) g_clear_error(&err);              // a camera without triggers is free-running already
    } else {
      arv_camera_set_trigger(camera_, options_.trigger.c_str(), &err);
      MVALIGN_RETURN_IF_ERROR(take_error(err, "aravis: " + name_ + ": trigger " + options_.trigger));
    }
    if (options_.frame_rate_hz > 0) {
      arv_camera_set_frame_rate(camera_, options_.frame_rate_hz, &err);
      MVALIGN_RETURN_IF_ERROR(take_error(err, "aravis: " + name_ + ": frame rate " + std::to_string(options_.frame_rate_hz) + " Hz"));
    }
    if (options_.exposure_us > 0) {
      arv_camera_set_exposure_time(camera_, options_.exposure_us, &err);
      MVALIGN_RETURN_IF_ERROR(take_error(err, "aravis: " + name_ + ": exposure " + std::to_string(options_.exposure_us) + " us"));
    }
    for (const std::string& f : options_.features) {
      const std::string key = f.substr(0, f.find('=')), value = f.substr(f.find('=') + 1);
      arv_device_set_features_from_string(device, f.c_str(), &err);
      MVALIGN_RETURN_IF_ERROR(take_error(err, "aravis: " + name_ + ": feature " + f));
      Result<std::string> back = read_feature(device, key);
      if (!back) return back.status();
      if (!same_value(*back, value))
        return Status(ErrorCode::kFailedPrecondition, "aravis: " + name_ + ": feature " + key + " set to " + value + " reads back " + *back);
    }
    const char* format = arv_camera_get_pixel_format_as_string(camera_, nullptr);
    took << "PixelFormat=" << (format ? format : "?");
    if (arv_camera_is_frame_rate_available(camera_, nullptr)) took << " AcquisitionFrameRate=" << arv_camera_get_frame_rate(camera_, nullptr);
    if (arv_camera_is_exposure_time_available(camera_, nullptr)) took << " ExposureTime=" << arv_camera_get_exposure_time(camera_, nullptr) << "us";
    gint width = 0, height = 0;
    arv_camera_get_region(camera_, nullptr, nullptr, &width, &height, nullptr);
    took << " " << width << "x" << height;
    if (!options_.trigger.empty()) took << " trigger=" << options_.trigger;
    for (const std::string& f : options_.features) took << " " << f;
    settings_ = took.str();
    if (arv_camera_is_gv_device(camera_)) {
      // Aravis' packet socket (root only) listens on the interface discovery chose, which is not
      // the loopback a local camera streams over: plain sockets there.
      ArvGvDevice* gv = ARV_GV_DEVICE(device);
      GSocketAddress* address = arv_gv_device_get_device_address(gv);
      if (address && g_inet_address_get_is_loopback(g_inet_socket_address_get_address(G_INET_SOCKET_ADDRESS(address))))
        arv_gv_device_set_stream_options(gv, ARV_GV_STREAM_OPTION_PACKET_SOCKET_DISABLED);
      arv_camera_gv_auto_packet_size(camera_, nullptr);
    }
    return Status::ok();
  }

  Result<std::string> read_feature(ArvDevice* device, const std::string& key) {
    ArvGcNode* node = arv_device_get_feature(device, key.c_str());
    if (!node || !ARV_IS_GC_FEATURE_NODE(node)) return Status(ErrorCode::kNotFound, "aravis: " + name_ + ": no feature " + key);
    GError* err = nullptr;
    const char* v = arv_gc_feature_node_get_value_as_string(ARV_GC_FEATURE_NODE(node), &err);
    MVALIGN_RETURN_IF_ERROR(take_error(err, "aravis: " + name_ + ": reading " + key));
    return std::string(v ? v : "");
  }

  Status start_stream() {
    GError* err = nullptr;
    stream_ = arv_camera_create_stream(camera_, nullptr, nullptr, &err);
    if (!stream_) return err ? take_error(err, "aravis: " + name_ + ": stream") : Status(ErrorCode::kIo, "aravis: " + name_ + ": no stream");
    if (ARV_IS_GV_STREAM(stream_))
      g_object_set(stream_, "packet-resend", options_.packet_resend ? ARV_GV_STREAM_PACKET_RESEND_ALWAYS : ARV_GV_STREAM_PACKET_RESEND_NEVER,
                   "socket-buffer", ARV_GV_STREAM_SOCKET_BUFFER_AUTO, nullptr);
    const guint payload = arv_camera_get_payload(camera_, &err);
    MVALIGN_RETURN_IF_ERROR(take_error(err, "aravis: " + name_ + ": payload size"));
    for (int i = 0; i < options_.buffers; ++i) arv_stream_push_buffer(stream_, arv_buffer_new(payload, nullptr));
    arv_camera_set_acquisition_mode(camera_, ARV_ACQUISITION_MODE_CONTINUOUS, &err);
    MVALIGN_RETURN_IF_ERROR(take_error(err, "aravis: " + name_ + ": acquisition mode"));
    arv_camera_start_acquisition(camera_, &err);
    return take_error(err, "aravis: " + name_ + ": start acquisition");
  }

  void requeue() {
    if (buffer_ && stream_) arv_stream_push_buffer(stream_, buffer_);
    else if (buffer_) g_object_unref(buffer_);
    buffer_ = nullptr;
  }

  std::string name_, settings_;
  SourceOptions options_;
  ArvCamera* camera_ = nullptr;
  ArvStream* stream_ = nullptr;
  ArvBuffer* buffer_ = nullptr;
  gulong lost_handler_ = 0;
  std::atomic<bool> lost_{false};
};

}  // namespace

Result<std::unique_ptr<FrameSource>> make_aravis_source(const std::string& camera, const SourceOptions& options) {
  return std::unique_ptr<FrameSource>(new AravisSource(camera, options));
}

}  // namespace mvalign::capture
