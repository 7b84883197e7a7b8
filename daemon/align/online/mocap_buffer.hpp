// The mocap the online aligner aligns against: a fixed reference performance (recorded-apart
// sessions), or the live stream as it arrives, bounded in memory. Frames are held by frame
// number from the first one kept; a short run of dropped frames is filled by interpolation, a
// long silence starts the buffer again.
#pragma once

#include <cstdint>

#include "core/messages.hpp"
#include "core/sequence.hpp"

namespace mvalign {

class MocapBuffer {
 public:
  explicit MocapBuffer(double keep_s) : keep_s_(keep_s) {}

  void set_reference(MocapSequence reference);  // live frames are ignored from then on
  void feed(const MocapFrame& frame);
  void clear();                                 // the live mocap (a reference stays)

  bool fixed() const { return fixed_; }
  const MocapSequence& sequence() const { return mocap_; }
  // One past the newest live frame number held (no limit for a reference).
  std::int64_t end_number() const;
  // Frames of sequence() that had arrived when end_number() was `end` (a live sequence as it was).
  int frames_before(std::int64_t end) const;
  double frame_of(double mocap_time_s) const { return (mocap_time_s - mocap_.start_time_s) * mocap_.rate_hz; }

 private:
  void restart(const MocapFrame& frame);
  void fill_gap_behind(int at, Joint joint);

  double keep_s_;
  bool fixed_ = false;
  MocapSequence mocap_;
  std::int64_t first_number_ = 0;  // frame number of row 0
};

}  // namespace mvalign
