// One camera published: a grab thread takes frames from the FrameSource as they come and queues
// a few (capture.queue_frames); the publishing thread encodes and sends them. A camera never waits
// for the publisher (with the queue full the oldest frame is skipped and counted as
// capture_dropped); a file does (nothing of it is skipped). A lost camera is reported in the
// Status stream, closed and tried again every reopen_every_s; frames already sent and recorded stay.
#pragma once

#include <atomic>
#include <cstdint>
#include <string>

#include "app/capture/capture_config.hpp"
#include "core/status.hpp"

namespace mvalign::capture_app {

struct CaptureReport {
  std::uint64_t published = 0;        // VideoFrames sent
  std::uint64_t source_dropped = 0;   // lost before the host had them
  std::uint64_t capture_dropped = 0;  // skipped because the publisher was behind
  std::uint64_t losses = 0, reopens = 0;
  double encode_ms_p50 = 0, encode_ms_p99 = 0;  // per frame: conversion, encoding and send [ms]
  std::string source;                 // the source's description
  std::string to_json() const;
};

// Runs until the end of a file, max_frames / max_seconds, or `stop`. Errors: a source that cannot
// be opened the first time, a recording that cannot be written, an endpoint that cannot be bound.
Result<CaptureReport> run_capture(const CaptureConfig& config, const std::atomic<bool>& stop);

}  // namespace mvalign::capture_app
