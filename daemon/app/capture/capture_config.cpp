#include "app/capture/capture_config.hpp"

namespace mvalign::capture_app {

Status CaptureConfig::check() const {
  if (source.empty()) return invalid_argument("capture.source is empty: give --source gst:PIPELINE, aravis:CAMERA or v4l2:/dev/videoN");
  if (publish.empty()) return invalid_argument("capture.publish is empty");
  if (keep_all != "auto" && keep_all != "true" && keep_all != "false") return invalid_argument("capture.keep_all must be auto, true or false");
  if (send_hwm < 1) return invalid_argument("capture.send_hwm must be >= 1");
  if (queue_frames < 1 || queue_frames > 64) return invalid_argument("capture.queue_frames must be in [1, 64]");
  if (!(lost_after_s > 0 && reopen_every_s > 0 && status_period_s > 0)) return invalid_argument("capture timeouts and periods must be positive");
  if (max_frames < 0 || max_seconds < 0) return invalid_argument("capture.max_frames and capture.max_seconds must be >= 0");
  MVALIGN_RETURN_IF_ERROR(source_options.check());
  return encode.check();
}

SettingsTable settings_of(CaptureConfig* c) {
  SettingsTable t;
  t.add("capture.source", &c->source, "gst:PIPELINE (ends in appsink name=mvalign, added if absent), aravis:CAMERA, v4l2:/dev/videoN");
  t.add("capture.publish", &c->publish, "bound PUB endpoint of the VideoFrame stream (and this process's Status)");
  t.add("capture.camera_id", &c->camera_id, "the camera's name in every VideoFrame (and the Envelope source)");
  t.add("capture.encoding", &c->encode.encoding, "raw (as the source gives it) or jpeg");
  t.add("capture.jpeg_quality", &c->encode.jpeg_quality, "JPEG quality 1..100");
  t.add("capture.scale", &c->encode.scale, "downscale factor in (0, 1] for a preview stream (1: full size)");
  t.add("capture.keep_all", &c->keep_all, "auto: a file waits for its subscribers, a camera drops for slow ones; true / false force it");
  t.add("capture.wait_subscriber_s", &c->wait_subscriber_s, "keep-all: wait for a first subscriber this long before the first frame (0: do not wait, e.g. a file only recorded)", "s");
  t.add("capture.send_hwm", &c->send_hwm, "frames queued per subscriber");
  t.add("capture.queue_frames", &c->queue_frames, "frames queued between grabbing and publishing: a camera drops the oldest beyond it, a file waits");
  t.add("capture.lost_after_s", &c->lost_after_s, "a camera that sends nothing this long is reported lost and reopened", "s");
  t.add("capture.reopen_every_s", &c->reopen_every_s, "how often a lost camera is tried again", "s");
  t.add("capture.status_period_s", &c->status_period_s, "Status period", "s");
  t.add("capture.record", &c->record, "MCAP file of every frame and status published; empty: no recording");
  t.add("capture.max_frames", &c->max_frames, "stop after this many frames (0: at the end of a file, or on SIGINT / SIGTERM)");
  t.add("capture.max_seconds", &c->max_seconds, "stop after this long (0: no limit)", "s");
  t.add("capture.buffers", &c->source_options.buffers, "buffers queued in the driver or the camera stream");
  t.add("capture.aravis.pixel_format", &c->source_options.pixel_format, "GenICam PixelFormat, e.g. Mono8, BayerRG8; empty: the camera's");
  t.add("capture.aravis.frame_rate_hz", &c->source_options.frame_rate_hz, "AcquisitionFrameRate; 0: the camera's", "Hz");
  t.add("capture.aravis.exposure_us", &c->source_options.exposure_us, "ExposureTime; 0: the camera's", "us");
  t.add("capture.aravis.trigger", &c->source_options.trigger, "trigger source (Line1, Software, ...: the sync box's line); empty: free-running");
  t.add("capture.aravis.features", &c->source_options.features, "further GenICam features as \"Name=Value\", set in order and read back");
  t.add("capture.aravis.packet_resend", &c->source_options.packet_resend, "GigE Vision: ask the camera to resend lost packets");
  t.add("capture.v4l2.width_px", &c->source_options.width_px, "frame width; 0: the driver's", "px");
  t.add("capture.v4l2.height_px", &c->source_options.height_px, "frame height; 0: the driver's", "px");
  t.add("capture.v4l2.fourcc", &c->source_options.fourcc, "pixel format as a FourCC (YUYV, MJPG, GREY ...); empty: the driver's");
  return t;
}

}  // namespace mvalign::capture_app
