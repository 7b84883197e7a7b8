#include "app/capture/capture_session.hpp"

#include <chrono>
#include <condition_variable>
#include <cstdio>
#include <deque>
#include <mutex>
#include <optional>
#include <thread>
#include <vector>

#include "io/recording/session_recording.hpp"
#include "io/transport/publisher.hpp"
#include "io/transport/stream_monitor.hpp"

namespace mvalign::capture_app {
namespace {

using transport::monotonic_ns;

// A frame that outlives the source's buffer: its metadata and its own copy of the pixels.
struct HeldFrame {
  capture::CapturedFrame meta;
  std::vector<std::uint8_t> pixels;
};

// Frames handed from the grab thread to the publisher: a few, to ride out a moment's delay. When
// it is full a camera drops the oldest (counted: the publisher is behind, the newest matters); a
// file waits. Pixel buffers are reused, not reallocated per frame.
class FrameQueue {
 public:
  FrameQueue(bool keep_all, std::size_t capacity) : keep_all_(keep_all), capacity_(capacity) {}
  // False when closed while waiting.
  bool put(const capture::CapturedFrame& f) {
    std::unique_lock lock(mutex_);
    if (keep_all_) taken_.wait(lock, [&] { return queue_.size() < capacity_ || closed_; });
    if (closed_) return false;
    if (queue_.size() >= capacity_) {
      spare_.push_back(std::move(queue_.front()));
      queue_.pop_front();
      ++overwritten_;
    }
    HeldFrame slot;
    if (!spare_.empty()) {
      slot = std::move(spare_.back());
      spare_.pop_back();
    }
    slot.meta = f;
    slot.pixels.assign(f.pixels.begin(), f.pixels.end());
    queue_.push_back(std::move(slot));
    filled_.notify_one();
    return true;
  }
  // Waits up to timeout_s for the oldest frame; the one in *out goes back to the spares.
  bool take(HeldFrame* out, double timeout_s) {
    std::unique_lock lock(mutex_);
    if (!filled_.wait_for(lock, std::chrono::duration<double>(timeout_s), [&] { return !queue_.empty(); })) return false;
    if (!out->pixels.empty()) spare_.push_back(std::move(*out));
    *out = std::move(queue_.front());
    queue_.pop_front();
    out->meta.pixels = out->pixels;
    taken_.notify_one();
    return true;
  }
  void close() {
    std::lock_guard lock(mutex_);
    closed_ = true;
    taken_.notify_all();
    filled_.notify_all();
  }
  std::uint64_t overwritten() const {
    std::lock_guard lock(mutex_);
    return overwritten_;
  }

 private:
  const bool keep_all_;
  const std::size_t capacity_;
  mutable std::mutex mutex_;
  std::condition_variable filled_, taken_;
  std::deque<HeldFrame> queue_;
  std::vector<HeldFrame> spare_;
  bool closed_ = false;
  std::uint64_t overwritten_ = 0;
};

// What the grab thread says about the source, read by the publisher for Status.
struct SourceState {
  std::mutex mutex;
  std::string description, lost_reason;
  bool streaming = false, ended = false;
  Status file_error;  // what stopped a file before its end
  capture::SourceCounters counters;
  std::uint64_t losses = 0;
};

class CaptureSession {
 public:
  CaptureSession(const CaptureConfig& c, std::unique_ptr<capture::FrameSource> source, bool keep_all)
      : config_(c), source_(std::move(source)), keep_all_(keep_all), queue_(keep_all, static_cast<std::size_t>(c.queue_frames)) {}

  Result<CaptureReport> run(const std::atomic<bool>& stop) {
    zmq::context_t ctx(1);
    // Keeping all, a short queue passes the subscriber's pace back to the file (frames of 6 MB
    // must not pile up in memory), and closing waits up to a minute for the last ones to go out.
    const int hwm = keep_all_ ? std::min(config_.send_hwm, 4) : config_.send_hwm;
    Result<transport::Publisher> pub = transport::Publisher::open(
        ctx, {.endpoint = config_.publish, .send_hwm = hwm, .keep_all = keep_all_, .linger_ms = keep_all_ ? 60000 : 200}, config_.camera_id);
    if (!pub) return pub.status();
    if (!config_.record.empty()) {
      Result<recording::Recorder> r = recording::Recorder::create(config_.record, {{"tool", "mvalign-capture"}, {"source", config_.source}});
      if (!r) return r.status();
      recorder_ = std::move(*r);
    }
    if (keep_all_ && config_.wait_subscriber_s > 0 && !pub->wait_for_subscriber(config_.wait_subscriber_s, &stop))
      return Status(ErrorCode::kFailedPrecondition, config_.publish + ": no subscriber within " + std::to_string(config_.wait_subscriber_s) + " s");
    started_ns_ = monotonic_ns();
    std::atomic<bool> grab_stop{false};
    std::thread grab([&] { grab_loop(stop, grab_stop); });
    Status st = publish_loop(*pub, stop);
    grab_stop = true;
    queue_.close();
    grab.join();
    publish_status(*pub, true);
    {
      std::lock_guard lock(state_.mutex);
      if (st && !state_.file_error) st = state_.file_error.with_context("after " + std::to_string(published_) + " frames (those are sent and recorded)");
    }
    if (recorder_) {
      Status closed = recorder_->close();
      if (st && !closed) st = closed;
    }
    pub->close();
    if (!st) return st;
    return report();
  }

 private:
  // Grab thread: frames into the queue; a camera's losses reported and reopened; the end of a file,
  // or an error in it, ends it.
  void grab_loop(const std::atomic<bool>& stop, const std::atomic<bool>& grab_stop) {
    std::int64_t last_frame_ns = monotonic_ns();
    bool open = true;  // opened by run_capture
    while (!stop && !grab_stop) {
      if (!open) {
        Status st = source_->open();
        if (!st) {
          set_lost(st.message(), false);
          std::this_thread::sleep_for(std::chrono::duration<double>(config_.reopen_every_s));
          continue;
        }
        open = true;
        last_frame_ns = monotonic_ns();
        std::lock_guard lock(state_.mutex);
        state_.streaming = true;
        state_.lost_reason.clear();
        state_.description = source_->describe();
        std::fprintf(stderr, "mvalign-capture: %s: back\n", state_.description.c_str());
      }
      capture::CapturedFrame frame;
      Result<capture::Pull> p = source_->next(0.2, &frame);
      const bool silent = p && *p == capture::Pull::kTimeout && source_->live() && monotonic_ns() - last_frame_ns > config_.lost_after_s * 1e9;
      if (!p && !source_->live()) {  // a damaged file: an error, not a camera to reopen (that would start it again)
        std::lock_guard lock(state_.mutex);
        state_.file_error = p.status();
        break;
      }
      if (!p || silent) {
        set_lost(p ? "no frame for " + std::to_string(config_.lost_after_s) + " s" : p.status().message(), true);
        source_->close();
        open = false;
        continue;
      }
      if (*p == capture::Pull::kEnd) break;
      if (*p == capture::Pull::kTimeout) continue;
      last_frame_ns = monotonic_ns();
      exposures_ += frame.dropped_before;
      frame.index = exposures_++;
      if (!queue_.put(frame)) break;
      std::lock_guard lock(state_.mutex);
      state_.counters = source_->counters();
    }
    std::lock_guard lock(state_.mutex);
    state_.counters = source_->counters();
    state_.ended = true;
    source_->close();
  }

  void set_lost(const std::string& why, bool new_loss) {
    std::lock_guard lock(state_.mutex);
    if (new_loss) {
      ++state_.losses;
      std::fprintf(stderr, "mvalign-capture: %s lost: %s; reopening every %.1f s\n", state_.description.c_str(), why.c_str(), config_.reopen_every_s);
    }
    state_.streaming = false;
    state_.lost_reason = why;
    state_.counters = source_->counters();
  }

  Status publish_loop(transport::Publisher& pub, const std::atomic<bool>& stop) {
    capture::FrameEncoder encoder(config_.encode);
    HeldFrame held;
    std::int64_t next_status = monotonic_ns();
    for (;;) {
      if (monotonic_ns() >= next_status) {
        publish_status(pub, false);
        next_status += static_cast<std::int64_t>(config_.status_period_s * 1e9);
      }
      if (stop) break;
      if (config_.max_seconds > 0 && monotonic_ns() - started_ns_ > config_.max_seconds * 1e9) break;
      if (config_.max_frames > 0 && published_ >= static_cast<std::uint64_t>(config_.max_frames)) break;
      if (!queue_.take(&held, 0.05)) {
        bool ended;
        {
          std::lock_guard lock(state_.mutex);
          ended = state_.ended;
        }
        if (!ended) continue;
        if (!queue_.take(&held, 0)) break;  // the grab thread is done: what it queued last still goes out
      }
      const std::int64_t t0 = monotonic_ns();
      Result<capture::EncodedImage> image = encoder.encode(held.meta);
      if (!image) return image.status().with_context(config_.camera_id + " frame " + std::to_string(published_));
      MVALIGN_RETURN_IF_ERROR(send_frame(pub, held.meta, *image));
      encode_ms_.add((monotonic_ns() - t0) * 1e-6);
    }
    return Status::ok();
  }

  Status send_frame(transport::Publisher& pub, const capture::CapturedFrame& f, const capture::EncodedImage& image) {
    VideoFrame v;
    v.index = f.index;  // lost frames (at the source, or overwritten in the queue) leave gaps
    v.exposure_start_t_ns = f.exposure_t_ns;
    v.clock = f.exposure_t_ns ? f.clock : ClockSource::kHostMonotonic;
    v.arrival_t_ns = f.arrival_t_ns;
    v.arrival_clock = v.clock == ClockSource::kHostMonotonic ? ClockSource::kUnknown : ClockSource::kHostMonotonic;
    v.width = image.width;
    v.height = image.height;
    v.pixel_format = image.format;
    v.stride_bytes = image.stride_bytes;
    v.camera_id = config_.camera_id;
    v.device_frame_id = f.device_frame_id;
    v.dropped_before = f.dropped_before;
    {
      std::lock_guard lock(state_.mutex);
      v.source_dropped = state_.counters.dropped;
    }
    v.capture_dropped = queue_.overwritten();
    if (image.width != f.width || image.height != f.height) {
      v.full_width = f.width;
      v.full_height = f.height;
    }
    const std::string bytes = pub.publish_video(v, image.bytes, monotonic_ns(), ClockSource::kHostMonotonic, keep_all_ ? 30.0 : 0.0);
    if (bytes.empty()) return Status(ErrorCode::kFailedPrecondition, config_.publish + ": the subscriber took nothing for 30 s");
    ++published_;
    if (recorder_) {
      Status st = recorder_->record(transport::kVideoTopic, static_cast<std::uint64_t>(transport::realtime_ns()), std::span(reinterpret_cast<const std::uint8_t*>(bytes.data()), bytes.size()));
      if (!st) return st.with_context("capture.record");
    }
    return Status::ok();
  }

  void publish_status(transport::Publisher& pub, bool final) {
    DaemonStatus s;
    StreamStats stream;
    std::string message;
    {
      std::lock_guard lock(state_.mutex);
      s.state = final ? DaemonState::kStopped : state_.streaming ? DaemonState::kTracking : DaemonState::kAcquiring;
      stream.received = published_;
      stream.dropped = state_.counters.dropped + queue_.overwritten();
      stream.stalled = !state_.streaming;
      message = state_.description + ": " + std::to_string(published_) + " frames published, " + std::to_string(state_.counters.dropped) +
                " lost at the source, " + std::to_string(queue_.overwritten()) + " skipped by capture";
      if (state_.counters.resent_packets || state_.counters.missing_packets)
        message += ", packets resent " + std::to_string(state_.counters.resent_packets) + " missing " + std::to_string(state_.counters.missing_packets);
      if (state_.losses) message += ", camera lost " + std::to_string(state_.losses) + " times, reopened " + std::to_string(state_.counters.reopened);
      if (!state_.streaming && !state_.lost_reason.empty()) message += "; camera lost: " + state_.lost_reason + " (reopening)";
    }
    const double up_s = (monotonic_ns() - started_ns_) * 1e-9;
    stream.name = config_.camera_id;
    stream.rate_hz = static_cast<float>(up_s > 0 ? (published_ - published_at_status_) / std::max(config_.status_period_s, 1e-3) : 0);
    published_at_status_ = published_;
    stream.last_t_ns = monotonic_ns();
    s.streams.push_back(stream);
    s.uptime_s = up_s;
    s.latencies = {{"encode_and_send", static_cast<float>(encode_ms_.percentile(0.5)), static_cast<float>(encode_ms_.percentile(0.99))}};
    s.recording = recorder_.has_value();
    s.recording_path = config_.record;
    s.message = message;
    const std::string bytes = pub.publish(s, transport::realtime_ns(), ClockSource::kHostRealtime, keep_all_ ? 1.0 : 0.0);
    if (recorder_ && !bytes.empty())
      (void)recorder_->record(transport::kStatusTopic, static_cast<std::uint64_t>(transport::realtime_ns()), std::span(reinterpret_cast<const std::uint8_t*>(bytes.data()), bytes.size()));
  }

  CaptureReport report() {
    CaptureReport r;
    std::lock_guard lock(state_.mutex);
    r.published = published_;
    r.source_dropped = state_.counters.dropped;
    r.capture_dropped = queue_.overwritten();
    r.losses = state_.losses;
    r.reopens = state_.counters.reopened;
    r.encode_ms_p50 = encode_ms_.percentile(0.5);
    r.encode_ms_p99 = encode_ms_.percentile(0.99);
    r.source = state_.description;
    return r;
  }

 public:
  void set_opened(std::string description) {  // run_capture opened the source
    state_.description = std::move(description);
    state_.streaming = true;
  }

 private:
  const CaptureConfig& config_;
  std::unique_ptr<capture::FrameSource> source_;
  const bool keep_all_;
  FrameQueue queue_;
  SourceState state_;
  std::optional<recording::Recorder> recorder_;
  transport::LatencySummary encode_ms_;
  std::uint64_t published_ = 0, published_at_status_ = 0;
  std::int64_t exposures_ = 0;  // grab thread only
  std::int64_t started_ns_ = 0;
};

}  // namespace

std::string CaptureReport::to_json() const {
  char b[512];
  std::snprintf(b, sizeof b,
                "{\"published\": %llu, \"source_dropped\": %llu, \"capture_dropped\": %llu, \"losses\": %llu, \"reopens\": %llu, "
                "\"encode_ms_p50\": %.3f, \"encode_ms_p99\": %.3f, ",
                static_cast<unsigned long long>(published), static_cast<unsigned long long>(source_dropped),
                static_cast<unsigned long long>(capture_dropped), static_cast<unsigned long long>(losses), static_cast<unsigned long long>(reopens),
                encode_ms_p50, encode_ms_p99);
  std::string out = b;
  out += "\"source\": ";
  out += '"';
  for (char c : source) {
    if (c == '"' || c == '\\') out += '\\';
    if (static_cast<unsigned char>(c) >= 0x20) out += c;
  }
  return out + "\"}";
}

Result<CaptureReport> run_capture(const CaptureConfig& config, const std::atomic<bool>& stop) {
  MVALIGN_RETURN_IF_ERROR(config.check());
  Result<std::unique_ptr<capture::FrameSource>> source = capture::make_frame_source(config.source, config.source_options);
  if (!source) return source.status();
  // The first open must succeed: a wrong name or pipeline is an error, not a camera to wait for.
  MVALIGN_RETURN_IF_ERROR((*source)->open());
  const bool keep_all = config.keep_all == "auto" ? !(*source)->live() : config.keep_all == "true";
  std::fprintf(stderr, "mvalign-capture: %s -> %s (%s)\n", (*source)->describe().c_str(), config.publish.c_str(),
               keep_all ? "every frame kept for the subscribers" : "a slow subscriber skips frames");
  const std::string description = (*source)->describe();
  CaptureSession session(config, std::move(*source), keep_all);
  session.set_opened(description);
  return session.run(stop);
}

}  // namespace mvalign::capture_app
