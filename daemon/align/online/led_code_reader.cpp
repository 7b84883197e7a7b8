#include "align/online/led_code_reader.hpp"

#include <algorithm>
#include <array>
#include <cmath>

extern "C" {
#include "core/sb_led_code.h"
}

namespace mvalign {

namespace {
// Frames between searches while no phase is held: often while the window fills, then less
// (a region that blinks with something else must not cost a core).
constexpr int kSearchEveryFilling = 8, kSearchEveryFull = 30;

// The code's bits in pulse order, generated once by the firmware's own LFSR.
const std::array<std::uint8_t, kLedCodePeriod>& code_bits() {
  static const auto bits = [] {
    std::array<std::uint8_t, kLedCodePeriod> b{};
    std::uint16_t state = sb_led_code_state(0);
    for (auto& bit : b) {
      bit = static_cast<std::uint8_t>(sb_led_code_bit_of_state(state));
      state = sb_led_code_step(state);
    }
    return b;
  }();
  return bits;
}

// Frames whose bit is the code's at pulse frame + phase; `bits` hold frames modulo the period
// and phase is in [0, period).
int agreeing(const std::vector<std::pair<std::int64_t, int>>& bits, std::int64_t phase) {
  const auto& code = code_bits();
  int agree = 0;
  for (const auto& [residue, bit] : bits) {
    const std::int64_t at = residue + phase;
    agree += code[static_cast<std::size_t>(at < kLedCodePeriod ? at : at - kLedCodePeriod)] == bit;
  }
  return agree;
}
}  // namespace

int led_code_bit(std::int64_t index) { return code_bits()[static_cast<std::size_t>(index % kLedCodePeriod)]; }

Status LedCodeReaderOptions::check() const {
  if (min_frames < 16 || window_frames < min_frames) return invalid_argument("sync.led_min_frames must be >= 16 and sync.led_window_frames >= it");
  if (!(min_agreement > 0.5 && min_agreement <= 1) || !(min_margin > 0 && min_margin < min_agreement - 0.5))
    return invalid_argument("sync.led_min_agreement must be in (0.5, 1] and sync.led_min_margin in (0, min_agreement - 0.5)");
  if (!(min_contrast > 0)) return invalid_argument("sync.led_min_contrast must be > 0");
  return Status::ok();
}

LedCodeReader::LedCodeReader(const LedCodeReaderOptions& options) : options_(options) {}

void LedCodeReader::reset() {
  levels_.clear();
  phase_.reset();
  agreement_ = 0;
  since_read_ = 0;
}

void LedCodeReader::feed(std::int64_t video_index, float level) {
  if (!std::isfinite(level) || video_index < 0) return;
  if (!levels_.empty() && video_index <= levels_.back().first) {
    if (video_index == levels_.back().first) return;  // a duplicate
    const std::uint64_t n = readings_;
    reset();
    readings_ = n;
  }
  levels_.emplace_back(video_index, level);
  while (static_cast<int>(levels_.size()) > options_.window_frames) levels_.pop_front();
  const int n = static_cast<int>(levels_.size());
  if (n >= options_.min_frames && (phase_ || ++since_read_ >= (n < options_.window_frames ? kSearchEveryFilling : kSearchEveryFull))) read();
}

// Two levels by 2-means (the LED off and on, wherever exposure puts them), a bit per frame by
// the midpoint; nothing when the levels are not apart by min_contrast spreads (no LED there).
std::vector<std::pair<std::int64_t, int>> LedCodeReader::bits() const {
  const auto [lo_it, hi_it] = std::minmax_element(levels_.begin(), levels_.end(), [](const auto& a, const auto& b) { return a.second < b.second; });
  double threshold = 0.5 * (lo_it->second + hi_it->second), lo = lo_it->second, hi = hi_it->second;
  for (int iteration = 0; iteration < 10; ++iteration) {
    double sum_lo = 0, sum_hi = 0;
    int n_lo = 0, n_hi = 0;
    for (const auto& [frame, level] : levels_) (level < threshold ? (sum_lo += level, ++n_lo) : (sum_hi += level, ++n_hi));
    if (n_lo == 0 || n_hi == 0) return {};
    lo = sum_lo / n_lo, hi = sum_hi / n_hi;
    threshold = 0.5 * (lo + hi);
  }
  double spread2 = 0;
  int n_hi = 0;
  for (const auto& [frame, level] : levels_) {
    const double centre = level < threshold ? lo : hi;
    spread2 += (level - centre) * (level - centre);
    n_hi += level >= threshold;
  }
  const double n = static_cast<double>(levels_.size()), spread = std::sqrt(spread2 / n);
  // The code is balanced: a region lit in under a fifth or over four fifths of the frames is no LED.
  if (!(hi - lo > options_.min_contrast * spread) || n_hi < 0.2 * n || n_hi > 0.8 * n) return {};
  std::vector<std::pair<std::int64_t, int>> out;
  out.reserve(levels_.size());
  for (const auto& [frame, level] : levels_) out.emplace_back(frame, level >= threshold ? 1 : 0);
  return out;
}

void LedCodeReader::read() {
  since_read_ = 0;
  std::vector<std::pair<std::int64_t, int>> residues = bits();
  if (residues.empty()) {
    agreement_ = 0;
    return;
  }
  for (auto& r : residues) r.first %= kLedCodePeriod;
  const double n = static_cast<double>(residues.size());
  if (phase_) {
    agreement_ = agreeing(residues, *phase_) / n;
    if (agreement_ >= options_.min_agreement) return;
    phase_.reset();  // the window no longer agrees: search again, now
  }
  // Every phase (32767 x the window: 5 ms at 120 frames).
  int best = 0, runner_up = 0;
  std::int64_t best_phase = 0;
  for (std::int64_t phase = 0; phase < kLedCodePeriod; ++phase) {
    const int agree = agreeing(residues, phase);
    if (agree > best) runner_up = best, best = agree, best_phase = phase;
    else if (agree > runner_up) runner_up = agree;
  }
  agreement_ = best / n;
  if (agreement_ >= options_.min_agreement && (best - runner_up) / n >= options_.min_margin) {
    phase_ = best_phase;
    ++readings_;
  }
}

}  // namespace mvalign
