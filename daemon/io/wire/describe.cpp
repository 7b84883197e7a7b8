#include <cstdio>

#include "io/wire/envelope_codec.hpp"

namespace mvalign::wire {
namespace {

constexpr const char* kCommands[] = {"state_query", "start", "stop", "reset", "load_reference", "recording_start", "recording_stop"};
constexpr const char* kStates[] = {"idle", "acquiring", "tracking", "relocalising", "stopped"};
constexpr const char* kResultStates[] = {"acquiring", "provisional", "committed"};

template <class E, std::size_t N>
const char* name_of(const char* const (&names)[N], E e) {
  const auto i = static_cast<std::size_t>(e);
  return i < N ? names[i] : "unknown";
}

struct Describe {
  std::string operator()(const MocapFrame& m) const {
    int occluded = 0;
    for (bool o : m.occluded) occluded += o;
    char b[160];
    std::snprintf(b, sizeof b, "frame %lld at %g Hz, subject '%s', %d/%d joints occluded, %zu markers",
                  static_cast<long long>(m.frame_number), m.rate_hz, m.subject.c_str(), occluded, kJointCount, m.markers.size());
    return b;
  }
  std::string operator()(const KeypointFrame& k) const {
    char b[160];
    std::snprintf(b, sizeof b, "video frame %lld from '%s', %zu persons", static_cast<long long>(k.video_frame_index),
                  k.detector.c_str(), k.persons.size());
    return b;
  }
  std::string operator()(const VideoFrame& v) const {
    char b[256];
    std::snprintf(b, sizeof b, "frame %lld, %ux%u, format %d, %zu bytes, device frame %lld, dropped %llu at the source / %llu by capture",
                  static_cast<long long>(v.index), v.width, v.height, static_cast<int>(v.pixel_format), v.data.size(),
                  static_cast<long long>(v.device_frame_id), static_cast<unsigned long long>(v.source_dropped),
                  static_cast<unsigned long long>(v.capture_dropped));
    return b;
  }
  std::string operator()(const SyncEvent& s) const {
    char b[120];
    std::snprintf(b, sizeof b, "channel %u %s edge %llu at %lld ns", s.channel, s.rising ? "rising" : "falling",
                  static_cast<unsigned long long>(s.counter), static_cast<long long>(s.t_ns));
    return b;
  }
  std::string operator()(const AlignmentResult& r) const {
    char b[160];
    std::snprintf(b, sizeof b, "video frame %lld -> mocap %.4f s, %s, mean residual %.1f px", static_cast<long long>(r.video_frame_index),
                  r.mocap_time_s, name_of(kResultStates, r.state), r.mean_residual_px);
    return b;
  }
  std::string operator()(const DaemonStatus& s) const {
    return std::string(name_of(kStates, s.state)) + ", " + std::to_string(s.streams.size()) + " streams, '" + s.message + "'";
  }
  std::string operator()(const ControlRequest& r) const {
    return std::string("#") + std::to_string(r.request_id) + " " + name_of(kCommands, r.command) + " '" + r.argument + "'";
  }
  std::string operator()(const ControlReply& r) const {
    return std::string("#") + std::to_string(r.request_id) + (r.ok ? " ok" : " failed") + " '" + r.message + "', state " + name_of(kStates, r.state);
  }
  std::string operator()(const Heartbeat& h) const { return "every " + std::to_string(h.period_ms) + " ms"; }
  std::string operator()(const TruthFrame& t) const {
    char text[128];
    std::snprintf(text, sizeof text, "video frame %lld at %.4f s shows mocap %.4f s", static_cast<long long>(t.video_frame_index),
                  t.video_time_s, t.mocap_time_s);
    return text;
  }
};

}  // namespace

std::string describe(const Message& m) {
  return "seq " + std::to_string(m.header.seq) + " from '" + m.header.source + "' at " + std::to_string(m.header.t_ns) +
         " ns: " + payload_name(m.payload) + " " + std::visit(Describe{}, m.payload);
}

}  // namespace mvalign::wire
