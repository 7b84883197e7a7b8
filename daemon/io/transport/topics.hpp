// The topics of every stream, defined once: the first frame of each [topic, Envelope] message on
// ZeroMQ and the channel names of session recordings. client/mvalign/topics.py mirrors them (a
// test holds the two lists equal).
#pragma once

#include <string_view>

#include "core/messages.hpp"

namespace mvalign::transport {

inline constexpr const char* kMocapTopic = "/mocap";
inline constexpr const char* kKeypointsTopic = "/keypoints";
inline constexpr const char* kVideoTopic = "/video";
inline constexpr const char* kSyncTopic = "/sync";
inline constexpr const char* kTruthTopic = "/truth";
inline constexpr const char* kResultsTopic = "/results";
inline constexpr const char* kStatusTopic = "/status";
inline constexpr const char* kControlTopic = "/control";
inline constexpr const char* kPreviewTopic = "/preview";  // the daemon's latest-only copy of the video

// The topic a payload is sent and recorded under.
const char* topic_of(const Payload& payload);

// The input streams a daemon monitors, by name ("mocap", "keypoints", "video", "sync").
enum class InputStream { kMocap, kKeypoints, kVideo, kSync };
inline constexpr InputStream kInputStreams[] = {InputStream::kMocap, InputStream::kKeypoints, InputStream::kVideo, InputStream::kSync};
const char* stream_name(InputStream s);
// Which input stream a payload belongs to; false for outputs (results, status, truth, control).
bool input_stream_of(const Payload& payload, InputStream* stream);
// Which input stream a topic names; unknown topics count against the keypoints, the stream that matters most.
InputStream input_stream_of_topic(std::string_view topic);

}  // namespace mvalign::transport
