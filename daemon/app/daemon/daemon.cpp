#include "app/daemon/daemon.hpp"

#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <ctime>
#include <map>
#include <set>
#include <optional>
#include <zmq.hpp>

#include "align/online/online_aligner.hpp"
#include "app/daemon/marker_joints.hpp"
#include "app/daemon/step_worker.hpp"
#include "formats/calibration.hpp"
#include "formats/load.hpp"
#include "io/recording/session_recording.hpp"
#include "io/transport/curve_keys.hpp"
#include "io/transport/frame_rate_check.hpp"
#include "io/transport/input_hub.hpp"
#include "io/transport/publisher.hpp"
#include "io/transport/zap_authenticator.hpp"
#include "io/wire/envelope_codec.hpp"

namespace mvalign::daemon {
namespace {

using transport::InputStream;
using transport::monotonic_ns;
std::int64_t wall_ns() { return transport::realtime_ns(); }

std::string format_hz(double hz) {
  char b[32];
  std::snprintf(b, sizeof b, "%.2f", hz);
  return b;
}

std::span<const std::uint8_t> bytes_of(const zmq::message_t& m) {
  return {static_cast<const std::uint8_t*>(m.data()), m.size()};
}
std::span<const std::uint8_t> bytes_of(const std::string& s) {
  return {reinterpret_cast<const std::uint8_t*>(s.data()), s.size()};
}

DaemonState state_of(OnlineState s) {
  switch (s) {
    case OnlineState::kAcquiring: return DaemonState::kAcquiring;
    case OnlineState::kTracking: return DaemonState::kTracking;
    case OnlineState::kRelocalising: return DaemonState::kRelocalising;
  }
  return DaemonState::kIdle;
}

// `path`, or the first of path-2, path-3 ... (before the extension) that does not exist.
std::string unused_path(const std::string& path) {
  namespace fs = std::filesystem;
  const fs::path p(path);
  for (int n = 2; fs::exists(p) && n < 100000; ++n) {
    const fs::path next = p.parent_path() / (p.stem().string() + "-" + std::to_string(n) + p.extension().string());
    if (!fs::exists(next)) return next.string();
  }
  return path;
}

const char* command_name(ControlCommand c) {
  switch (c) {
    case ControlCommand::kStateQuery: return "state query";
    case ControlCommand::kStart: return "start";
    case ControlCommand::kStop: return "stop";
    case ControlCommand::kReset: return "reset";
    case ControlCommand::kLoadReference: return "load reference";
    case ControlCommand::kRecordingStart: return "recording start";
    case ControlCommand::kRecordingStop: return "recording stop";
  }
  return "unknown command";
}

constexpr const char* kStepsDoneEndpoint = "inproc://mvalignd-steps-done";

class DaemonImpl final : public Daemon {
 public:
  DaemonImpl(DaemonConfig c, OnlineAlignOptions o, std::optional<MocapSequence> reference, std::string curve_secret)
      : config_(std::move(c)), options_(o), aligner_(o), reference_(std::move(reference)), curve_secret_(std::move(curve_secret)) {
    if (reference_) aligner_.set_reference(*reference_);
    running_ = config_.start_running;
  }

  Status run(const std::atomic<bool>& stop) override {
    try {
      return loop(stop);
    } catch (const zmq::error_t& e) {
      close_recording();
      close_outputs();
      return Status(ErrorCode::kIo, std::string("ZeroMQ: ") + e.what());
    }
  }

 private:
  Status loop(const std::atomic<bool>& stop) {
    zmq::context_t& ctx = ctx_;
    transport::InputHub::Options in;
    in.max_message_bytes = config_.max_message_bytes;
    in.limits.follow_stall_s = config_.stall_s;
    in.limits.mocap_source = config_.mocap_source;
    in.limits.keypoints_source = config_.keypoints_source;
    in.limits.max_video_rate_hz = std::max(in.limits.max_video_rate_hz, config_.alignment.video_rate_hz);
    Result<transport::InputHub> hub = transport::InputHub::open(ctx, config_.input_endpoints, in,
                                                                [this](const std::string& kind, const std::string& detail) { note(kind, detail); });
    if (!hub) return hub.status();
    inputs_ = std::move(*hub);
    if (!curve_secret_.empty()) {  // who may connect: answered before any CURVE socket binds
      std::set<std::string> allowed;
      if (!config_.client_keys.empty()) {
        allowed.insert(config_.client_keys.begin(), config_.client_keys.end());
        allowed.insert(config_.control_keys.begin(), config_.control_keys.end());
      }
      Result<std::unique_ptr<transport::ZapAuthenticator>> zap = transport::ZapAuthenticator::start(ctx, std::move(allowed));
      if (!zap) return zap.status();
      zap_ = std::move(*zap);
    }
    // An acquisition commits its whole window at once, and the frames that came while it ran
    // follow as fast as the window steps catch up: the queue must hold that burst. The longest is
    // an acquisition that waited for a confident offset (3 x acquire_s) on a replay faster than
    // real time.
    const int burst = static_cast<int>(2 * (3 * config_.alignment.acquire_s + 5) * config_.alignment.video_rate_hz);
    MVALIGN_RETURN_IF_ERROR(bind_output(&results_, config_.results_endpoint, std::max(config_.send_hwm, burst)));
    MVALIGN_RETURN_IF_ERROR(bind_output(&status_, config_.status_endpoint, 100));
    MVALIGN_RETURN_IF_ERROR(bind_output(&preview_, config_.preview_endpoint, 2));  // latest-frame semantics: a slow viewer skips
    zmq::socket_t control(ctx, zmq::socket_type::router);
    control.set(zmq::sockopt::linger, 0);
    control.set(zmq::sockopt::maxmsgsize, std::int64_t{1} << 20);  // a ControlRequest is a few hundred bytes
    transport::make_curve_server(control, curve_secret_);  // as the outputs: only clients with its public key
    control.bind(config_.control_endpoint);
    if (config_.record) MVALIGN_RETURN_IF_ERROR(open_recording(config_.recording_path));

    started_ns_ = monotonic_ns();
    std::int64_t next_status = started_ns_;
    zmq::socket_t steps_done(ctx, zmq::socket_type::pull);  // the workers' wake-up calls
    steps_done.set(zmq::sockopt::linger, 0);
    steps_done.bind(kStepsDoneEndpoint);
    std::vector<zmq::pollitem_t> items;
    inputs_.append_poll_items(&items);
    items.push_back({steps_done.handle(), 0, ZMQ_POLLIN, 0});
    items.push_back({control.handle(), 0, ZMQ_POLLIN, 0});
    while (!stop) {
      const std::int64_t wait_ms = std::clamp<std::int64_t>((next_status - monotonic_ns()) / 1'000'000, 0, 50);
      try {
        zmq::poll(items.data(), items.size(), std::chrono::milliseconds(wait_ms));
      } catch (const zmq::error_t& e) {
        if (e.num() == EINTR) continue;  // a signal (SIGTERM sets `stop`)
        throw;
      }
      const std::int64_t polled = monotonic_ns();
      bool had_input = false;
      for (std::size_t i = 0; i < inputs_.size(); ++i) {
        if (!(items[i].revents & ZMQ_POLLIN)) continue;
        had_input = true;
        // Drain, but let the status and control in regularly.
        inputs_.drain(i, monotonic_ns(), 1000, [this](const transport::Delivery& d) { on_input(d); });
      }
      inputs_.check_connections();
      if (items[inputs_.size()].revents & ZMQ_POLLIN)
        for (zmq::message_t m; steps_done.recv(m, zmq::recv_flags::dontwait);) {}
      if (items.back().revents & ZMQ_POLLIN) on_control(control);
      drive_steps();
      const std::int64_t now = monotonic_ns();
      // The end of the keypoint stream (or a stall): commit what is pending instead of waiting.
      // Judged when the poll returned with no input: a long step on this thread is not a stall.
      if (!had_input && inputs_.monitor(InputStream::kKeypoints).stalled(polled, config_.stall_s) && aligner_.video_rows() > 0 && !flushed_since_last_keypoints_) {
        publish_results(aligner_.flush(), false);
        flushed_since_last_keypoints_ = true;
      }
      if (now >= next_status) {
        publish_status(now);
        next_status += static_cast<std::int64_t>(config_.status_period_s * 1e9);
        if (next_status < now) next_status = now + static_cast<std::int64_t>(config_.status_period_s * 1e9);
      }
    }
    publish_results(aligner_.flush(), false);
    publish_status(monotonic_ns());
    close_recording();
    // The context waits for every socket: close ours before it goes.
    inputs_.close();
    steps_done.close();
    control.close();
    close_outputs();
    return Status::ok();
  }

  Status bind_output(transport::Publisher* out, const std::string& endpoint, int hwm) {
    Result<transport::Publisher> p = transport::Publisher::open(ctx_, {.endpoint = endpoint, .send_hwm = hwm, .curve_secret = curve_secret_}, config_.source_name);
    if (!p) return p.status();
    *out = std::move(*p);
    return Status::ok();
  }

  void close_outputs() {
    results_.close();
    status_.close();
    preview_.close();
  }

  // The aligner's steps on the workers: hand back what is done, hand out what is due. Results do
  // not depend on how long the workers take (only when they come out), overdue ones aside.
  void drive_steps() {
    for (bool progress = true; progress;) {
      progress = false;
      double solve_ms = 0;
      if (std::optional<AcquireSolution> a = acquisitions_.take(&solve_ms)) {
        acquire_ms_.add(solve_ms);
        publish_results(aligner_.apply_acquire(std::move(*a)), false);  // a burst: not a latency
        progress = true;
      }
      if (std::optional<CameraSolution> c = cameras_.take(&solve_ms)) {
        camera_ms_.add(solve_ms);
        aligner_.apply_camera(std::move(*c));
        progress = true;
      }
      if (std::optional<WindowSolution> w = windows_.take(&solve_ms)) {
        window_ms_.add(solve_ms);
        publish_results(aligner_.apply_window(std::move(*w)));
        progress = true;
      }
      if (!acquisitions_.busy())
        if (std::optional<AcquireJob> job = aligner_.prepare_acquire()) acquisitions_.submit(std::move(*job)), progress = true;
      if (!cameras_.busy())
        if (std::optional<CameraJob> job = aligner_.prepare_camera()) cameras_.submit(std::move(*job)), progress = true;
      if (!windows_.busy())
        if (std::optional<WindowJob> job = aligner_.prepare_window()) {
          windows_.submit(std::move(*job));
          window_submitted_ns_ = monotonic_ns();
          progress = true;
        }
    }
    std::vector<AlignmentResult> overdue = aligner_.commit_overdue(overdue_frame(monotonic_ns()));
    if (!overdue.empty())
      note("results overdue", std::to_string(overdue.size()) + " frames from " + std::to_string(overdue.front().video_frame_index) +
                                  " went out on the predicted warp: no window step within alignment.window_wait_ms");
    publish_results(std::move(overdue));
  }

  // With the window worker busy for longer than `window_wait_ms` (an overloaded machine), due
  // results go out on the predicted warp rather than later: the frame up to which they may.
  std::int64_t overdue_frame(std::int64_t now) const {
    if (!windows_.busy() || now - window_submitted_ns_ < static_cast<std::int64_t>(config_.window_wait_ms * 1e6)) return -1;
    return aligner_.newest_frame();
  }

  void on_input(const transport::Delivery& d) {
    const std::int64_t now = monotonic_ns();
    const Message* m = &d.message;
    if (!d.stream) {  // not an input: another process's Status (a capture's camera lost ...) is passed on in ours
      if (const auto* s = std::get_if<DaemonStatus>(&m->payload); s && m->header.source != config_.source_name)
        if (upstream_.size() < 16 || upstream_.count(m->header.source)) upstream_[m->header.source] = s->message;
      return;
    }
    const bool is_video = *d.stream == InputStream::kVideo;
    if (recorder_ && (!is_video || config_.record_video)) record(transport::topic_of(m->payload), d.envelope);
    if (is_video) {
      preview_.send(transport::kPreviewTopic, d.envelope);
      return;
    }
    if (!running_) return;
    if (const auto* f = std::get_if<MocapFrame>(&m->payload)) {
      const std::optional<MocapFrame> from_markers = marker_joints_.joints_for(*f, m->header.source);
      aligner_.feed_mocap(from_markers ? *from_markers : *f, m->header.t_ns, m->header.clock);
    } else if (const auto* e = std::get_if<SyncEvent>(&m->payload)) {
      aligner_.feed_sync(*e);
    } else if (const auto* k = std::get_if<KeypointFrame>(&m->payload)) {
      flushed_since_last_keypoints_ = false;
      if (const std::optional<double> hz = video_rate_.add(k->video_frame_index, k->capture_t_ns))
        note("video rate differs", "the keypoint frames' capture times say " + format_hz(*hz) + " Hz, camera.video_rate_hz is " +
                                       format_hz(config_.alignment.video_rate_hz) + ": the alignment reads frame numbers at the configured rate; set it to the camera's");
      received_at_[k->video_frame_index] = now;
      // Entries go when their frame is committed; a stream that never gets its first alignment
      // (keypoints without mocap) must not grow this for ever.
      if (received_at_.size() > kMaxPendingFrames) received_at_.erase(received_at_.begin());
      const std::int64_t t0 = monotonic_ns();
      publish_results(aligner_.feed_keypoints(*k));  // "acquiring" results until the first alignment
      drive_steps();
      align_ms_.add((monotonic_ns() - t0) * 1e-6);
    }
  }

  // Ingest-to-publish beyond the lag: from the arrival of frame v + lag_frames (which makes frame
  // v due) to v's first result going out: "acquiring" until the first alignment, committed after.
  // Ingest-to-commit: the same to v's committed result; it includes the frames that arrive while
  // the first alignment solves, and waits for window steps. Frames committed in a burst (at
  // acquisition, or at the end of a stream) count in neither.
  void publish_results(std::vector<AlignmentResult> results, bool count_latency = true) {
    for (AlignmentResult& r : results) {
      const std::int64_t now = monotonic_ns(), v = r.video_frame_index;
      const bool committed = r.state == ResultState::kCommitted;
      auto it = received_at_.find(v);
      r.stage_times.received_t_ns = it != received_at_.end() ? it->second : 0;
      r.stage_times.aligned_t_ns = now;
      r.stage_times.published_t_ns = now;
      const std::string bytes = results_.publish(r, wall_ns(), ClockSource::kHostRealtime);
      if (recorder_ && !bytes.empty()) record(transport::kResultsTopic, bytes_of(bytes));
      if (count_latency) {
        // Frames the schedule commits before frame v + lag arrives count as no wait at all.
        auto due = received_at_.find(v + options_.lag_frames);
        const double wait_ms = due != received_at_.end() ? (now - due->second) * 1e-6 : 0.0;
        if (v >= first_unpublished_) ingest_ms_.add(wait_ms);
        if (committed) commit_ms_.add(wait_ms);
      }
      first_unpublished_ = std::max(first_unpublished_, v + 1);
      if (committed && it != received_at_.end()) received_at_.erase(received_at_.begin(), std::next(it));
      published_ += committed;
    }
  }

  void publish_status(std::int64_t now) {
    DaemonStatus s;
    s.state = running_ ? state_of(aligner_.state()) : DaemonState::kIdle;
    s.uptime_s = (now - started_ns_) * 1e-9;
    s.streams = inputs_.stats(now, config_.stall_s);
    s.latencies = {{"align", static_cast<float>(align_ms_.percentile(0.5)), static_cast<float>(align_ms_.percentile(0.99))},
                   {"ingest_to_publish", static_cast<float>(ingest_ms_.percentile(0.5)), static_cast<float>(ingest_ms_.percentile(0.99))},
                   {"ingest_to_commit", static_cast<float>(commit_ms_.percentile(0.5)), static_cast<float>(commit_ms_.percentile(0.99))},
                   {"window_step", static_cast<float>(window_ms_.percentile(0.5)), static_cast<float>(window_ms_.percentile(0.99))},
                   {"camera_step", static_cast<float>(camera_ms_.percentile(0.5)), static_cast<float>(camera_ms_.percentile(0.99))},
                   {"acquisition", static_cast<float>(acquire_ms_.percentile(0.5)), static_cast<float>(acquire_ms_.percentile(0.99))}};
    s.sync_confidence = static_cast<float>(aligner_.temporal_confidence());
    if (aligner_.camera()) {
      s.camera_rotation_sd_deg = aligner_.camera()->rotation_sd_deg;
      s.camera_position_sd_m = aligner_.camera()->position_sd_m;
    }
    s.lag_frames = options_.lag_frames;
    s.recording = recorder_.has_value();
    s.recording_path = recorder_ ? recorder_->path().string() : "";
    std::string msg = std::to_string(published_) + " results committed";
    if (reference_) msg += ", reference " + reference_->source.path;
    if (aligner_.relocalisations() > 0) msg += ", camera relocalised " + std::to_string(aligner_.relocalisations()) + " times";
    for (InputStream k : {InputStream::kMocap, InputStream::kKeypoints})
      if (inputs_.monitor(k).stalled(now, config_.stall_s)) msg += std::string(", ") + transport::stream_name(k) + " stalled";
    if (aligner_.warp_locked()) {
      char line[96];
      std::snprintf(line, sizeof line, ", warp locked to a line (rate %+.0f ppm, sd %.1f ms)", (aligner_.warp_lock().rate() - 1) * 1e6, aligner_.warp_lock().residual_s() * 1e3);
      msg += line;
    }
    if (aligner_.sync_clock().seen()) msg += ", " + aligner_.sync_clock().describe();
    if (config_.alignment.frame_sync) {
      char line[160];
      std::snprintf(line, sizeof line, ", frame-synchronised: video frame i at the reference's start %+.3f s + i / %s Hz", config_.alignment.frame_sync_offset_s,
                    format_hz(config_.alignment.video_rate_hz).c_str());
      msg += aligner_.frame_synced() ? line : ", alignment.frame_sync waits for a reference performance (alignment.reference or load_reference)";
      if (const std::int64_t outside = aligner_.frames_outside_reference(); outside > 0)
        msg += ", " + std::to_string(outside) + " video frames fall outside the reference's time (video longer than the mocap, or alignment.frame_sync_offset_s wrong): they show its nearest end";
    }
    if (marker_joints_.frames_filled() > 0)
      msg += ", mocap joints from Plug-in-Gait markers (" + std::to_string(marker_joints_.frames_filled()) + " frames)";
    if (aligner_.warp_lock().breaks() > 0) msg += ", warp lock broken " + std::to_string(aligner_.warp_lock().breaks()) + " times";
    if (aligner_.reacquisitions() > 0) msg += ", warp reacquired " + std::to_string(aligner_.reacquisitions()) + " times";
    if (aligner_.confirmed_losses() > 0) msg += ", warp confirmed after " + std::to_string(aligner_.confirmed_losses()) + " rises of the residuals";
    if (!aligner_.acquisition_choice().empty()) msg += "; " + aligner_.acquisition_choice();
    if (zap_ && zap_->refused() > 0) {
      const transport::Refusal r = zap_->last_refusal();
      msg += "; connections refused x" + std::to_string(zap_->refused()) + " (last: key " + r.key_z85 + " from " + r.address + ")";
    }
    for (const auto& [kind, seen] : problems_) msg += "; " + kind + " x" + std::to_string(seen.first) + " (last: " + seen.second + ")";
    for (const auto& [source, message] : upstream_) msg += "; " + source + ": " + message;
    s.message = msg;
    const std::string bytes = status_.publish(s, wall_ns(), ClockSource::kHostRealtime);
    if (recorder_ && !bytes.empty()) record(transport::kStatusTopic, bytes_of(bytes));
  }

  void on_control(zmq::socket_t& control) {
    std::vector<zmq::message_t> parts;
    while (transport::receive_multipart(control, &parts)) {
      // ROUTER: [identity, (empty,) request]
      ControlReply reply;
      Result<Message> m = parts.size() >= 2 ? wire::decode(bytes_of(parts.back())) : Result<Message>(parse_error("no request frame"));
      if (!m || !std::holds_alternative<ControlRequest>(m->payload)) {
        reply.ok = false;
        reply.message = m ? "not a ControlRequest" : m.status().message();
      } else if (const auto& request = std::get<ControlRequest>(m->payload); !may_command(request.command, transport::user_id_of(parts.back()))) {
        reply = {request.request_id, false, "refused: this client's key is not in security.control_keys", DaemonState::kIdle};
        note("commands refused", "key " + transport::user_id_of(parts.back()) + ": " + command_name(request.command));
      } else {
        reply = handle(std::get<ControlRequest>(m->payload));
        if (recorder_) record(transport::kControlTopic, bytes_of(parts.back()));
      }
      reply.state = running_ ? state_of(aligner_.state()) : DaemonState::kIdle;
      const std::string bytes = wire::encode(Message{{control_seq_++, wall_ns(), ClockSource::kHostRealtime, config_.source_name}, reply});
      for (std::size_t i = 0; i + 1 < parts.size(); ++i) control.send(parts[i], zmq::send_flags::sndmore);
      control.send(zmq::buffer(bytes), zmq::send_flags::dontwait);
      if (recorder_) record(transport::kControlTopic, bytes_of(bytes));
      parts.clear();
    }
  }

  // With control keys, only they command; everyone who may connect may ask the state.
  bool may_command(ControlCommand command, const std::string& key) const {
    if (command == ControlCommand::kStateQuery || config_.control_keys.empty()) return true;
    return std::find(config_.control_keys.begin(), config_.control_keys.end(), key) != config_.control_keys.end();
  }

  ControlReply handle(const ControlRequest& r) {
    ControlReply reply{r.request_id, true, "", DaemonState::kIdle};
    switch (r.command) {
      case ControlCommand::kStateQuery:
        reply.message = std::to_string(published_) + " results committed, " + std::to_string(inputs_.monitor(InputStream::kKeypoints).received()) + " keypoint frames received";
        break;
      case ControlCommand::kStart: running_ = true; reply.message = "running"; break;
      case ControlCommand::kStop: running_ = false; reply.message = "stopped: inputs are counted and recorded, not aligned"; break;
      case ControlCommand::kReset:
        aligner_.reset();  // steps in flight belong to the old state: their solutions are dropped
        received_at_.clear();
        first_unpublished_ = 0;  // frame numbers may start again
        reply.message = "reset: acquiring again";
        break;
      case ControlCommand::kLoadReference: {
        Result<MocapSequence> m = load_mocap(r.argument);
        if (!m) {
          reply.ok = false;
          reply.message = m.status().message();
        } else {
          reference_ = *m;
          aligner_.set_reference(std::move(*m));
          reply.message = "reference " + r.argument + " loaded (" + std::to_string(reference_->frame_count) + " frames)";
        }
        break;
      }
      case ControlCommand::kRecordingStart: {
        close_recording();
        Status st = open_recording(r.argument);
        reply.ok = st.is_ok();
        reply.message = st.is_ok() ? "recording to " + recorder_->path().string() : st.message();
        break;
      }
      case ControlCommand::kRecordingStop:
        reply.message = recorder_ ? "recording " + recorder_->path().string() + " closed" : "was not recording";
        close_recording();
        break;
    }
    return reply;
  }

  Status open_recording(const std::string& explicit_path) {
    std::string path = explicit_path;
    if (path.empty()) {
      char name[64];
      const std::time_t t = std::time(nullptr);
      std::tm tm{};
      gmtime_r(&t, &tm);
      std::strftime(name, sizeof name, "mvalign-%Y%m%d-%H%M%S.mcap", &tm);
      path = (std::filesystem::path(config_.recording_dir) / name).string();
    }
    path = unused_path(path);  // a restarted daemon never writes over what the last one recorded
    Result<recording::Recorder> r = recording::Recorder::create(path, {{"tool", "mvalignd"}});
    if (!r) return r.status();
    recorder_ = std::move(*r);
    return Status::ok();
  }

  void record(const char* topic, std::span<const std::uint8_t> bytes) {
    Status st = recorder_->record(topic, static_cast<std::uint64_t>(wall_ns()), bytes);
    if (!st) {  // a full disk must not stop alignment: say so, keep the whole records, stop recording
      const std::uint64_t kept = recorder_->message_count();
      (void)recorder_->close();  // its summary may not fit either: the file then ends at its last whole record
      note("recording stopped", st.message() + " (" + std::to_string(kept) + " messages kept)");  // logged there
      recorder_.reset();
    }
  }

  // Problems seen, by kind: how often, and the latest detail (reported in every Status).
  // Logged too: the first ten of each kind, then every thousandth (a flood must not flood the log).
  void note(const std::string& kind, const std::string& detail) {
    auto& [count, last] = problems_[kind];
    ++count;
    last = detail;
    if (count <= 10 || count % 1000 == 0) std::fprintf(stderr, "mvalignd: %s (%llu): %s\n", kind.c_str(), static_cast<unsigned long long>(count), detail.c_str());
  }

  void close_recording() {
    if (!recorder_) return;
    Status st = recorder_->close();
    if (!st) std::fprintf(stderr, "mvalignd: %s\n", st.message().c_str());
    recorder_.reset();
  }

  DaemonConfig config_;
  OnlineAlignOptions options_;
  OnlineAligner aligner_;
  MarkerJoints marker_joints_;  // joints for frames of Plug-in-Gait markers alone
  transport::FrameRateCheck video_rate_{config_.alignment.video_rate_hz};  // are the keypoints at camera.video_rate_hz?
  std::optional<MocapSequence> reference_;
  std::string curve_secret_;  // 32 bytes, or empty: no CURVE
  bool running_ = true;
  zmq::context_t ctx_{1};  // before the sockets: destroyed after them
  std::unique_ptr<transport::ZapAuthenticator> zap_;  // with CURVE: who may connect
  transport::InputHub inputs_;
  transport::Publisher results_, status_, preview_;
  std::optional<recording::Recorder> recorder_;
  std::map<std::string, std::string> upstream_;  // the latest Status message of each input process, by source
  transport::LatencySummary align_ms_, ingest_ms_, commit_ms_, window_ms_, camera_ms_, acquire_ms_;  // [ms]: per frame on the loop, beyond the lag (first result, committed), worker solves
  std::int64_t first_unpublished_ = 0;  // frames before it have had a result
  std::map<std::int64_t, std::int64_t> received_at_;  // video frame -> when its keypoints arrived [ns]
  static constexpr std::size_t kMaxPendingFrames = 1 << 18;  // 73 minutes at 60 fps
  std::uint64_t control_seq_ = 0, published_ = 0;
  std::int64_t started_ns_ = 0;
  bool flushed_since_last_keypoints_ = false;
  std::map<std::string, std::pair<std::uint64_t, std::string>> problems_;
  // Acquisitions, window and camera steps, each kind on its own thread (declared after ctx_: they go first).
  StepWorker<WindowJob, WindowSolution> windows_{ctx_, kStepsDoneEndpoint, &OnlineAligner::solve_window};
  StepWorker<CameraJob, CameraSolution> cameras_{ctx_, kStepsDoneEndpoint, &OnlineAligner::solve_camera};
  StepWorker<AcquireJob, AcquireSolution> acquisitions_{ctx_, kStepsDoneEndpoint, &OnlineAligner::solve_acquire};
  std::int64_t window_submitted_ns_ = 0;
};

}  // namespace

Result<std::unique_ptr<Daemon>> Daemon::create(const DaemonConfig& c) {
  MVALIGN_RETURN_IF_ERROR(check_config(c));
  OnlineAlignOptions o = c.alignment;
  if (!c.calibration.empty()) {
    Result<CalibrationSet> set = read_calibration(c.calibration);
    if (!set) return set.status().with_context("camera.calibration");
    const CameraCalibration* cam = c.calibration_name.empty() ? &set->cameras.front() : set->find(c.calibration_name);
    if (!cam) return invalid_argument("camera.name: no camera '" + c.calibration_name + "' in " + c.calibration);
    o.intrinsics = cam->intrinsics;
  } else {
    o.intrinsics.width_px = c.width_px;
    o.intrinsics.height_px = c.height_px;
    o.intrinsics.fx_px = o.intrinsics.fy_px = c.focal_px;
    o.intrinsics.cx_px = 0.5 * c.width_px;
    o.intrinsics.cy_px = 0.5 * c.height_px;
  }
  MVALIGN_RETURN_IF_ERROR(o.check());
  std::optional<MocapSequence> reference;
  if (!c.reference.empty()) {
    Result<MocapSequence> m = load_mocap(c.reference);
    if (!m) return m.status().with_context("alignment.reference");
    reference = std::move(*m);
  }
  if (c.record && c.recording_path.empty()) {
    std::error_code ec;
    std::filesystem::create_directories(c.recording_dir, ec);
    if (ec) return Status(ErrorCode::kIo, "recording.directory: " + c.recording_dir + ": " + ec.message());
  }
  std::string secret_z85 = c.curve_secret_key;
  if (!c.curve_key_file.empty()) {
    Result<transport::CurveKeyPair> keys = transport::read_key_file(c.curve_key_file);
    if (!keys) return keys.status().with_context("security.curve_key_file");
    secret_z85 = keys->secret_z85;
  }
  std::string curve_secret;
  if (!secret_z85.empty()) {
    if (!zmq_has("curve")) return Status(ErrorCode::kFailedPrecondition, "security: this libzmq has no CURVE support");
    curve_secret = transport::key_of_z85(secret_z85);
  }
  return std::unique_ptr<Daemon>(new DaemonImpl(c, o, std::move(reference), std::move(curve_secret)));
}

}  // namespace mvalign::daemon
