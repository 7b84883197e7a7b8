#include "io/capture/frame_source.hpp"

namespace mvalign::capture {

Result<std::unique_ptr<FrameSource>> make_gst_source(const std::string& pipeline, const SourceOptions& options);
Result<std::unique_ptr<FrameSource>> make_aravis_source(const std::string& camera, const SourceOptions& options);
Result<std::unique_ptr<FrameSource>> make_v4l2_source(const std::string& device, const SourceOptions& options);

namespace {
[[maybe_unused]] Status not_built(const char* kind, const char* option) {
  return Status(ErrorCode::kUnsupported, std::string(kind) + " sources are not in this build: configure with -D" + option + "=ON");
}
}  // namespace

Status SourceOptions::check() const {
  if (!(frame_rate_hz >= 0 && frame_rate_hz < 10000)) return invalid_argument("capture.aravis.frame_rate_hz must be in [0, 10000) Hz");
  if (!(exposure_us >= 0)) return invalid_argument("capture.aravis.exposure_us must be >= 0");
  if (buffers < 2 || buffers > 64) return invalid_argument("capture.buffers must be in [2, 64]");
  for (const std::string& f : features)
    if (f.find('=') == std::string::npos || f.front() == '=') return invalid_argument("capture.aravis.features: '" + f + "' is not Name=Value");
  if (!fourcc.empty() && fourcc.size() != 4) return invalid_argument("capture.v4l2.fourcc: '" + fourcc + "' is not four characters");
  return Status::ok();
}

Result<std::unique_ptr<FrameSource>> make_frame_source(const std::string& spec, const SourceOptions& options) {
  MVALIGN_RETURN_IF_ERROR(options.check());
  const std::size_t colon = spec.find(':');
  const std::string kind = colon == std::string::npos ? "" : spec.substr(0, colon), rest = colon == std::string::npos ? "" : spec.substr(colon + 1);
  if (rest.empty()) return invalid_argument("--source '" + spec + "': expected gst:PIPELINE, aravis:CAMERA or v4l2:/dev/videoN");
  if (kind == "gst") {
#if MVALIGN_WITH_GST
    return make_gst_source(rest, options);
#else
    return not_built("gst", "MVALIGN_WITH_GST");
#endif
  }
  if (kind == "aravis") {
#if MVALIGN_WITH_ARAVIS
    return make_aravis_source(rest, options);
#else
    return not_built("aravis", "MVALIGN_WITH_ARAVIS");
#endif
  }
  if (kind == "v4l2") return make_v4l2_source(rest, options);
  return invalid_argument("--source '" + spec + "': unknown kind '" + kind + "' (gst, aravis or v4l2)");
}

std::uint32_t FrameSequence::on(std::int64_t id) {
  std::int64_t gap = 0;
  if (last_ >= 0 && id > last_ + 1) gap = id - last_ - 1;
  if (wrap_at_ > 0 && last_ >= 0 && id < last_ && last_ - id > wrap_at_ / 2) gap = (wrap_at_ - last_) + (id - 1);  // wrapped round
  const auto lost = static_cast<std::uint32_t>(std::min<std::int64_t>(gap, UINT32_MAX));
  last_ = id;
  lost_ += lost;
  return lost;
}

Status CountingSource::opened(Status steps) {
  if (!steps) {
    close();
    return steps;
  }
  sequence_.reset();
  if (opened_before_) ++counters_.reopened;
  opened_before_ = true;
  return steps;
}

std::uint32_t CountingSource::delivered(std::int64_t frame_id) {
  const std::uint32_t lost = frame_id >= 0 ? sequence_.on(frame_id) : 0;
  counters_.dropped += lost;
  ++counters_.delivered;
  return lost;
}

std::size_t min_row_bytes(PixelFormat f, std::uint32_t width) {
  switch (f) {
    case PixelFormat::kGray8:
    case PixelFormat::kBayerRggb8:
    case PixelFormat::kBayerBggr8:
    case PixelFormat::kBayerGrbg8:
    case PixelFormat::kBayerGbrg8:
    case PixelFormat::kNv12:
    case PixelFormat::kI420: return width;  // planar: the luma row
    case PixelFormat::kRgb8:
    case PixelFormat::kBgr8: return 3 * std::size_t{width};
    case PixelFormat::kYuyv:
    case PixelFormat::kUyvy: return 2 * std::size_t{width};
    default: return 0;
  }
}

std::size_t raw_frame_bytes(PixelFormat f, std::uint32_t width, std::uint32_t height, std::uint32_t stride_bytes) {
  const std::size_t row = stride_bytes ? stride_bytes : min_row_bytes(f, width);
  const bool planar = f == PixelFormat::kNv12 || f == PixelFormat::kI420;  // a half-height chroma plane below
  return planar ? row * height * 3 / 2 : row * height;
}

}  // namespace mvalign::capture
