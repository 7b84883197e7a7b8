// mvalign-syncbox's run: the box found (and found again after an unplug), its session started,
// its edges published as SyncEvents (box time and host time), a Status every period, a report
// at the end. The box's absence is not an error: the process waits for it, and says so.
#pragma once

#include <atomic>
#include <cstdint>
#include <string>

#include "app/syncbox/syncbox_config.hpp"
#include "core/status.hpp"

namespace mvalign::syncbox_app {

struct SyncBoxReport {
  std::string device;
  std::uint64_t sessions = 0, losses = 0, failed_starts = 0;
  std::uint64_t arrivals = 0;  // times a USB box was plugged in while it was waited for (hotplug)
  std::uint64_t published = 0, dropped_by_publisher = 0;
  DecoderCounters decoded;              // summed over sessions
  std::uint64_t box_errors = 0;         // frames of ours the box could not read
  double drift_ppm = 0, best_half_width_us = -1;
  std::string to_json() const;
};

Result<SyncBoxReport> run_syncbox(const SyncBoxConfig& config, const std::atomic<bool>& stop);

}  // namespace mvalign::syncbox_app
