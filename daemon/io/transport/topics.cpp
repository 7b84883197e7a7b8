#include "io/transport/topics.hpp"

namespace mvalign::transport {

const char* topic_of(const Payload& payload) {
  struct Visitor {
    const char* operator()(const MocapFrame&) const { return kMocapTopic; }
    const char* operator()(const KeypointFrame&) const { return kKeypointsTopic; }
    const char* operator()(const VideoFrame&) const { return kVideoTopic; }
    const char* operator()(const SyncEvent&) const { return kSyncTopic; }
    const char* operator()(const AlignmentResult&) const { return kResultsTopic; }
    const char* operator()(const DaemonStatus&) const { return kStatusTopic; }
    const char* operator()(const ControlRequest&) const { return kControlTopic; }
    const char* operator()(const ControlReply&) const { return kControlTopic; }
    const char* operator()(const Heartbeat&) const { return kStatusTopic; }
    const char* operator()(const TruthFrame&) const { return kTruthTopic; }
  };
  return std::visit(Visitor{}, payload);
}

const char* stream_name(InputStream s) {
  switch (s) {
    case InputStream::kMocap: return "mocap";
    case InputStream::kKeypoints: return "keypoints";
    case InputStream::kVideo: return "video";
    case InputStream::kSync: return "sync";
  }
  return "?";
}

bool input_stream_of(const Payload& payload, InputStream* stream) {
  if (std::holds_alternative<MocapFrame>(payload)) *stream = InputStream::kMocap;
  else if (std::holds_alternative<KeypointFrame>(payload)) *stream = InputStream::kKeypoints;
  else if (std::holds_alternative<VideoFrame>(payload)) *stream = InputStream::kVideo;
  else if (std::holds_alternative<SyncEvent>(payload)) *stream = InputStream::kSync;
  else return false;
  return true;
}

InputStream input_stream_of_topic(std::string_view topic) {
  if (topic == kMocapTopic) return InputStream::kMocap;
  if (topic == kVideoTopic) return InputStream::kVideo;
  if (topic == kSyncTopic) return InputStream::kSync;
  return InputStream::kKeypoints;
}

}  // namespace mvalign::transport
