// Reads the sync box's LED frame code back from video: the LED in view shows one bit per trigger
// pulse of a maximal-length sequence (firmware/core/sb_led_code.h, period 32767), so the
// brightness of its region over a few dozen frames tells which pulse each frame was exposed at,
// whatever the latency between exposure and arrival and whatever frames were lost on the way.
// Robust: the two brightness levels are found from the data (auto exposure and gain may move
// them), a frame or two read wrong is outvoted, and a region without a blinking LED never reads.
// Pure: fed levels as the frames arrive.
#pragma once

#include <cstdint>
#include <deque>
#include <optional>
#include <utility>
#include <vector>

#include "core/status.hpp"

namespace mvalign {

struct LedCodeReaderOptions {
  int window_frames = 120;       // recent frames read against the code
  int min_frames = 48;           // before a first reading (the code's runs are at most 15 long)
  double min_agreement = 0.9;    // of the window's bits with the best pulse phase ...
  double min_margin = 0.15;      // ... and this much less with any other (off-peak the code agrees ~50 %)
  double min_contrast = 4;       // the levels' separation over their spread within a level
  Status check() const;
};

class LedCodeReader {
 public:
  explicit LedCodeReader(const LedCodeReaderOptions& options = {});
  // `level`: the LED region's mean brightness in video frame `video_index` (any unit). Frames come
  // in order; gaps are lost frames. A frame index that goes back starts the reading again.
  void feed(std::int64_t video_index, float level);
  // The pulse shown by frame f is (f + phase) mod 32767, once read; the phase is kept while the
  // window agrees with it and read again when it no longer does (the box restarted).
  std::optional<std::int64_t> phase() const { return phase_; }
  double agreement() const { return agreement_; }  // of the window with the phase held, in [0, 1]
  std::uint64_t readings() const { return readings_; }  // phases read (a second means a restart)
  void reset();

 private:
  void read();
  std::vector<std::pair<std::int64_t, int>> bits() const;  // frame, bit; empty: no contrast

  LedCodeReaderOptions options_;
  std::deque<std::pair<std::int64_t, float>> levels_;  // frame, level
  std::optional<std::int64_t> phase_;
  double agreement_ = 0;
  std::uint64_t readings_ = 0;
  int since_read_ = 0;
};

// The code's bit at pulse `index` (index >= 0), from the firmware's own generator.
int led_code_bit(std::int64_t index);
constexpr std::int64_t kLedCodePeriod = 32767;

}  // namespace mvalign
