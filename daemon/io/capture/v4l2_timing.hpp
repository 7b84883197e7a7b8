// What a V4L2 buffer's metadata says about when its frame was exposed: pure, so that it is tested
// on recorded buffer metadata (tests/unit/capture_test.cpp) where no device exists.
//
// Drivers stamp a buffer on CLOCK_MONOTONIC (V4L2_BUF_FLAG_TIMESTAMP_MONOTONIC) either at the start
// of exposure (V4L2_BUF_FLAG_TSTAMP_SRC_SOE) or at the end of the frame (..._EOF, the default, most
// UVC webcams). An end-of-frame stamp is taken back by the readout time (the frame interval unless
// stated) to the start of exposure. A stamp copied from elsewhere (..._COPY) or unknown says
// nothing of exposure: the frame then has only its arrival time.
#pragma once

#include <cstdint>
#include <optional>

#include "core/messages.hpp"

namespace mvalign::capture {

struct V4l2BufferMeta {
  std::uint32_t flags = 0;         // v4l2_buffer.flags
  std::int64_t timestamp_ns = 0;   // v4l2_buffer.timestamp as ns
  std::uint32_t sequence = 0;      // v4l2_buffer.sequence
};

struct V4l2Exposure {
  std::optional<std::int64_t> start_t_ns;  // start of exposure on `clock` [ns]
  ClockSource clock = ClockSource::kUnknown;
  bool from_end_of_frame = false;          // taken back from an end-of-frame stamp
};

// readout_ns: how long before an end-of-frame stamp the exposure started (the frame interval for
// a rolling shutter read out over the whole frame time).
V4l2Exposure v4l2_exposure(const V4l2BufferMeta& meta, std::int64_t readout_ns);

}  // namespace mvalign::capture
