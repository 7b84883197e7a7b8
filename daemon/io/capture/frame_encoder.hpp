// A captured frame as it is published: raw as it came (no conversion, no copy here), or as JPEG,
// and optionally downscaled for previews (converted to BGR first). One encoder per stream: it
// keeps its working images between frames.
#pragma once

#include <cstdint>
#include <opencv2/core.hpp>
#include <span>
#include <string>
#include <vector>

#include "core/status.hpp"
#include "io/capture/frame_source.hpp"

namespace mvalign::capture {

struct EncodeOptions {
  std::string encoding = "raw";  // "raw" or "jpeg"
  int jpeg_quality = 90;         // 1..100
  double scale = 1;              // (0, 1]: downscale for a preview stream
  Status check() const;
};

struct EncodedImage {
  std::span<const std::uint8_t> bytes;  // valid until the next encode()
  std::uint32_t width = 0, height = 0, stride_bytes = 0;
  PixelFormat format = PixelFormat::kUnknown;
};

class FrameEncoder {
 public:
  explicit FrameEncoder(EncodeOptions o) : options_(std::move(o)) {}
  Result<EncodedImage> encode(const CapturedFrame& frame);

 private:
  EncodeOptions options_;
  cv::Mat bgr_, scaled_;
  std::vector<std::uint8_t> jpeg_;
};

// The frame as a BGR (or, for Gray8, a one-channel) image in `out`: a view where no conversion is
// needed. Errors name the format or a size that does not match the bytes.
Status to_bgr(const CapturedFrame& frame, cv::Mat* out);

}  // namespace mvalign::capture
