// Joints for live mocap frames that carry only labelled markers (a bridge streaming a Vicon or
// Qualisys Plug-in-Gait marker set without joint centres): the Plug-in-Gait model the file
// loaders use (formats/plugin_gait), a frame at a time. A stream's marker names come with its
// first frame and then now and again (the bridges send them once a second): the names a source
// sent last stand for its frames in between.
#pragma once

#include <cstdint>
#include <map>
#include <optional>
#include <string>

#include "core/messages.hpp"
#include "core/sequence.hpp"

namespace mvalign {

class MarkerJoints {
 public:
  // `frame` with joints from its markers, when it has no joint of its own and the names its
  // source (Envelope source and subject) sent last are a Plug-in-Gait set; nullopt otherwise.
  std::optional<MocapFrame> joints_for(const MocapFrame& frame, const std::string& source);
  std::int64_t frames_filled() const { return filled_; }

 private:
  struct Stream {
    MarkerSequence markers;  // one frame: the names, and the current frame's markers
    bool plugin_gait = false;
  };
  static constexpr std::size_t kMaxStreams = 64;
  std::map<std::string, Stream> streams_;
  std::int64_t filled_ = 0;
};

}  // namespace mvalign
