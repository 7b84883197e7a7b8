#include "io/capture/v4l2_timing.hpp"

#include <linux/videodev2.h>

namespace mvalign::capture {

V4l2Exposure v4l2_exposure(const V4l2BufferMeta& m, std::int64_t readout_ns) {
  V4l2Exposure e;
  if ((m.flags & V4L2_BUF_FLAG_TIMESTAMP_MASK) != V4L2_BUF_FLAG_TIMESTAMP_MONOTONIC || m.timestamp_ns <= 0) return e;
  e.clock = ClockSource::kHostMonotonic;
  if ((m.flags & V4L2_BUF_FLAG_TSTAMP_SRC_MASK) == V4L2_BUF_FLAG_TSTAMP_SRC_SOE) {
    e.start_t_ns = m.timestamp_ns;
  } else {
    e.start_t_ns = m.timestamp_ns - readout_ns;
    e.from_end_of_frame = true;
  }
  return e;
}

}  // namespace mvalign::capture
