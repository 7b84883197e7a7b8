// Benchmarks of the simulator (figures go to the README's performance table):
//   synth   a 5-minute session (mocap, keypoints, ground truth, every message) (issue: <= 10 s)
//   render  1280x720 frames of the shaded body (issue: >= 100 frames/s), and JPEG encoding apart
//   replay  mocap and keypoints over ZeroMQ on loopback at 50x real time and as fast as
//           taken, into a subscriber in this process (issue: >= 50x without loss)
// Usage: mvalign_sim_bench [synth|render|replay|all]
#include <atomic>
#include <chrono>
#include <cstdio>
#include <opencv2/imgcodecs.hpp>
#include <string>
#include <thread>
#include <zmq.hpp>

#include "sim/render/renderer.hpp"
#include "sim/replay/replayer.hpp"
#include "sim/session/session.hpp"
#include "sim/session/session_files.hpp"

#include "bench_util.hpp"

using namespace mvalign;
using bench::Clock;
using bench::peak_rss_mb;
using bench::seconds_since;

namespace {


sim::Session five_minutes() {
  sim::SessionOptions o;
  o.mocap.duration_s = 300;
  return *sim::synthesize_session(o);
}

void bench_synth() {
  const auto t0 = Clock::now();
  const sim::Session s = five_minutes();
  const double synth_s = seconds_since(t0);
  const auto t1 = Clock::now();
  const auto messages = sim::session_messages(s);
  const double encode_s = seconds_since(t1);
  std::printf("synth: 5-minute session (%d mocap frames, %zu video frames) in %.2f s, its %zu messages encoded in %.2f s; peak %.0f MB\n",
              s.mocap.mocap.frame_count, s.frames.size(), synth_s, messages.size(), encode_s, peak_rss_mb());
}

void bench_render() {
  sim::SessionOptions o;
  o.mocap.duration_s = 60;
  o.camera.width_px = 1280;
  o.camera.height_px = 720;
  o.camera.focal_px = 1000;
  const sim::Session s = *sim::synthesize_session(o);
  sim::Renderer renderer(1280, 720);
  cv::Mat frame;
  const int n = std::min<int>(900, static_cast<int>(s.frames.size()));
  const auto t0 = Clock::now();
  for (int i = 0; i < n; ++i) {
    std::array<Eigen::Vector3d, kJointCount> joints;
    sim::joints_at(s.video.mocap, s.frames[static_cast<std::size_t>(i)].true_time_s, &joints);
    renderer.render(joints, 1.7, s.camera_per_frame[static_cast<std::size_t>(i)], &frame);
  }
  const double render_s = seconds_since(t0);
  std::vector<std::uint8_t> jpeg;
  const auto t1 = Clock::now();
  for (int i = 0; i < 200; ++i) cv::imencode(".jpg", frame, jpeg, {cv::IMWRITE_JPEG_QUALITY, 85});
  const double jpeg_s = seconds_since(t1);
  std::printf("render: %d frames of 1280x720 in %.2f s = %.0f frames/s; JPEG encoding %.0f frames/s (%zu kB a frame)\n", n, render_s,
              n / render_s, 200 / jpeg_s, jpeg.size() / 1024);
}

void bench_replay(double speed) {
  const sim::Session s = five_minutes();
  std::vector<recording::RecordedMessage> messages;
  for (auto& m : sim::session_messages(s))
    if (m.topic == transport::kMocapTopic || m.topic == transport::kKeypointsTopic) messages.push_back(std::move(m));
  const std::string endpoint = "tcp://127.0.0.1:5699";
  std::atomic<std::uint64_t> received{0};
  std::atomic<bool> done{false};
  std::thread receiver([&] {
    zmq::context_t ctx(1);
    zmq::socket_t sub(ctx, zmq::socket_type::sub);
    sub.set(zmq::sockopt::rcvhwm, 1000);
    sub.connect(endpoint);
    sub.set(zmq::sockopt::subscribe, "");
    zmq::message_t topic, body;
    auto idle_since = Clock::now();
    while (!(done && seconds_since(idle_since) > 1.0)) {
      zmq::pollitem_t item{sub.handle(), 0, ZMQ_POLLIN, 0};
      zmq::poll(&item, 1, std::chrono::milliseconds(50));
      if (!(item.revents & ZMQ_POLLIN)) continue;
      while (sub.recv(topic, zmq::recv_flags::dontwait)) {
        (void)sub.recv(body);
        ++received;
        idle_since = Clock::now();
      }
    }
  });
  sim::ReplayOptions o;
  o.endpoint = endpoint;
  o.speed = speed;
  Result<sim::ReplayReport> r = sim::replay(sim::vector_source(&messages), o);
  done = true;
  receiver.join();
  if (!r) {
    std::printf("replay: %s\n", r.status().message().c_str());
    return;
  }
  std::uint64_t sent = 0;
  for (const auto& [topic, n] : r->sent) sent += n;
  std::printf("replay %s: %zu mocap+keypoint messages (%.0f s of session) in %.2f s = %.0fx real time; sent %llu, not taken %llu, received %llu%s\n",
              speed > 0 ? (std::to_string(static_cast<int>(speed)) + "x").c_str() : "as fast as taken", messages.size(), r->log_span_s,
              r->wall_s, r->log_span_s / r->wall_s, static_cast<unsigned long long>(sent), static_cast<unsigned long long>(r->not_taken),
              static_cast<unsigned long long>(received.load()), received == messages.size() ? " (no loss)" : " (LOSS)");
}

}  // namespace

int main(int argc, char** argv) {
  const std::string what = argc > 1 ? argv[1] : "all";
  if (what == "synth" || what == "all") bench_synth();
  if (what == "render" || what == "all") bench_render();
  if (what == "replay" || what == "all") {
    bench_replay(50);
    bench_replay(0);
  }
  return 0;
}
