// One interface for every camera: a FrameSource opens a device, a GStreamer pipeline or a file
// and hands out its frames with the best timestamp it knows (start of exposure on the device's
// or the pipeline's clock > the driver's buffer time > arrival) and where that time came from.
// The pixels stay in the source's own buffer (mapped, not copied) until the next call.
//
// Implementations: gst_source.cpp (`gst:PIPELINE`), aravis_source.cpp (`aravis:CAMERA`, GenICam
// through Aravis), v4l2_source.cpp (`v4l2:/dev/videoN`); make_frame_source() picks by prefix.
#pragma once

#include <cstdint>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "core/messages.hpp"
#include "core/status.hpp"

namespace mvalign::capture {

struct CapturedFrame {
  std::int64_t device_frame_id = -1;            // the source's own frame number; -1 none
  std::optional<std::int64_t> exposure_t_ns;    // start of exposure (or a file's presentation time) [ns]
  ClockSource clock = ClockSource::kUnknown;    // of exposure_t_ns
  std::int64_t arrival_t_ns = 0;                // when the host had the frame, CLOCK_MONOTONIC [ns]
  std::uint32_t width = 0, height = 0, stride_bytes = 0;
  PixelFormat format = PixelFormat::kUnknown;
  std::span<const std::uint8_t> pixels;         // valid until the next call on the source
  std::uint32_t dropped_before = 0;             // lost just before this one (a gap in device_frame_id)
  // Frames exposed before this one since the capture started, lost ones counted (set by the
  // capture, not the source): the published frame number, so that a sync box's exposure
  // counter is this number plus a constant.
  std::int64_t index = -1;
};

// What a source has counted since it was made (reopens included).
struct SourceCounters {
  std::uint64_t delivered = 0;      // frames handed out
  std::uint64_t dropped = 0;        // frames lost before the host had them (sequence gaps, incomplete buffers)
  std::uint64_t resent_packets = 0; // GigE Vision: packets the camera sent again on request
  std::uint64_t missing_packets = 0;
  std::uint64_t reopened = 0;       // times the source came back after a loss
};

enum class Pull { kFrame, kTimeout, kEnd };

class FrameSource {
 public:
  virtual ~FrameSource() = default;
  // Opens (or, after a loss, reopens) the source. Errors name what failed.
  virtual Status open() = 0;
  // Waits up to timeout_s for the next frame. An error means the source is lost: close(), then
  // open() again when it may be back.
  virtual Result<Pull> next(double timeout_s, CapturedFrame* frame) = 0;
  virtual void close() = 0;
  virtual SourceCounters counters() const = 0;
  // A camera drops frames it cannot hand over (the capture must keep up); a file waits (nothing
  // of it may be skipped). Known after open().
  virtual bool live() const = 0;
  // One line for logs and Status: "gst: v4l2src device=/dev/video0 ! ... (live, 1920x1080 YUY2)".
  virtual std::string describe() const = 0;
};

// Settings of the sources (capture.* in the settings table, app/capture/capture_config.cpp).
struct SourceOptions {
  // Aravis (GenICam).
  std::string pixel_format;              // e.g. "Mono8", "BayerRG8"; empty: the camera's
  double frame_rate_hz = 0;              // 0: the camera's
  double exposure_us = 0;                // 0: the camera's
  std::string trigger;                   // "" free-running; "Line1", "Software", ...: a trigger source (the sync box)
  std::vector<std::string> features;     // further "Name=Value" GenICam features, set in order and read back
  bool packet_resend = true;             // GigE Vision: ask the camera for lost packets again
  int buffers = 8;                       // buffers queued in the stream / driver
  // V4L2.
  std::uint32_t width_px = 0, height_px = 0;  // 0: the driver's
  std::string fourcc;                    // e.g. "YUYV", "MJPG"; empty: the driver's
  Status check() const;
};

// "gst:PIPELINE", "aravis:CAMERA" or "v4l2:/dev/videoN". Errors name the spec; a kind this build
// lacks says which build option it needs.
Result<std::unique_ptr<FrameSource>> make_frame_source(const std::string& spec, const SourceOptions& options);

// Tracks a source's frame numbers: how many were lost before each one. With `wrap_at`, numbers
// run 1..wrap_at and then from 1 again (GigE Vision's 16-bit block ids, which skip 0); any other
// number that goes back (a device restarted its counter) starts again without counting a loss.
class FrameSequence {
 public:
  explicit FrameSequence(std::int64_t wrap_at = 0) : wrap_at_(wrap_at) {}
  std::uint32_t on(std::int64_t frame_id);
  std::uint64_t lost() const { return lost_; }
  void reset() { last_ = -1; }

 private:
  std::int64_t wrap_at_, last_ = -1;
  std::uint64_t lost_ = 0;
};

// What every source keeps: its counters, its frame numbering, whether it was open before.
class CountingSource : public FrameSource {
 public:
  SourceCounters counters() const override { return counters_; }

 protected:
  explicit CountingSource(std::int64_t wrap_at = 0) : sequence_(wrap_at) {}
  // The end of open(): a failed step closes the source and is passed on; success counts a reopen.
  Status opened(Status steps);
  // A frame handed out with the source's frame number (or -1): frames lost just before it.
  std::uint32_t delivered(std::int64_t frame_id);

  SourceCounters counters_;
  FrameSequence sequence_;

 private:
  bool opened_before_ = false;
};

// The bytes of one row of a raw frame without padding, and of a whole raw frame (0 for encoded
// formats or an unknown one).
std::size_t min_row_bytes(PixelFormat f, std::uint32_t width);
std::size_t raw_frame_bytes(PixelFormat f, std::uint32_t width, std::uint32_t height, std::uint32_t stride_bytes);

}  // namespace mvalign::capture
