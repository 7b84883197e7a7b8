// When the live aligner's sliding-window steps run: one at every step_frames-th video frame (a
// fixed schedule in data time), at most one handed out at a time.
#pragma once

#include <cstdint>

namespace mvalign {

class WindowSchedule {
 public:
  explicit WindowSchedule(int step_frames) : step_frames_(step_frames) {}

  void start_at(std::int64_t frame) { last_ = frame; }  // the next step is step_frames later
  void reset() { last_ = 0, out_ = false; }
  std::int64_t last() const { return last_; }           // frame of the last step
  std::int64_t next() const { return last_ + step_frames_; }
  bool out() const { return out_; }                      // a step handed out and not yet back
  std::int64_t hand_out() { out_ = true; return last_ = next(); }  // the next step goes out: its frame
  void done() { out_ = false; }                          // its answer came back, or will be stale (a new epoch)
  void redo() { last_ -= step_frames_; }                 // the step in flight is to be prepared again

 private:
  int step_frames_;
  std::int64_t last_ = 0;
  bool out_ = false;
};

}  // namespace mvalign
