#include "io/capture/frame_encoder.hpp"

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

namespace mvalign::capture {
namespace {
Status convert_to_bgr(const CapturedFrame& f, cv::Mat* out);
}  // namespace

Status EncodeOptions::check() const {
  if (encoding != "raw" && encoding != "jpeg") return invalid_argument("capture.encoding must be raw or jpeg, not '" + encoding + "'");
  if (jpeg_quality < 1 || jpeg_quality > 100) return invalid_argument("capture.jpeg_quality must be in [1, 100]");
  if (!(scale > 0 && scale <= 1)) return invalid_argument("capture.scale must be in (0, 1]");
  return Status::ok();
}

Status to_bgr(const CapturedFrame& f, cv::Mat* out) {
  try {
    return convert_to_bgr(f, out);
  } catch (const cv::Exception& e) {  // a size or stride OpenCV refuses: the frame is bad, not us
    return Status(ErrorCode::kParse, std::string("a ") + std::to_string(f.width) + "x" + std::to_string(f.height) + " frame OpenCV cannot convert: " + e.what());
  }
}

namespace {
Status convert_to_bgr(const CapturedFrame& f, cv::Mat* out) {
  const int w = static_cast<int>(f.width), h = static_cast<int>(f.height);
  if (f.format == PixelFormat::kJpeg) {
    *out = cv::imdecode(cv::Mat(1, static_cast<int>(f.pixels.size()), CV_8U, const_cast<std::uint8_t*>(f.pixels.data())), cv::IMREAD_COLOR);
    if (out->empty()) return Status(ErrorCode::kParse, "a JPEG frame of " + std::to_string(f.pixels.size()) + " bytes does not decode");
    return Status::ok();
  }
  const std::size_t need = raw_frame_bytes(f.format, f.width, f.height, f.stride_bytes);
  if (f.stride_bytes && f.stride_bytes < min_row_bytes(f.format, f.width))
    return Status(ErrorCode::kParse, "a " + std::to_string(w) + "x" + std::to_string(h) + " frame with rows of " + std::to_string(f.stride_bytes) + " bytes: too short for its width");
  if (need == 0) return Status(ErrorCode::kUnsupported, "pixel format " + std::to_string(static_cast<int>(f.format)) + " cannot be converted");
  if (f.pixels.size() < need)
    return Status(ErrorCode::kParse, "a " + std::to_string(w) + "x" + std::to_string(h) + " frame of " + std::to_string(f.pixels.size()) + " bytes (needs " + std::to_string(need) + ")");
  auto* data = const_cast<std::uint8_t*>(f.pixels.data());
  const std::size_t stride = f.stride_bytes ? std::size_t{f.stride_bytes} : std::size_t{cv::Mat::AUTO_STEP};
  switch (f.format) {
    case PixelFormat::kGray8: *out = cv::Mat(h, w, CV_8UC1, data, stride); break;
    case PixelFormat::kBgr8: *out = cv::Mat(h, w, CV_8UC3, data, stride); break;
    case PixelFormat::kRgb8: cv::cvtColor(cv::Mat(h, w, CV_8UC3, data, stride), *out, cv::COLOR_RGB2BGR); break;
    case PixelFormat::kYuyv: cv::cvtColor(cv::Mat(h, w, CV_8UC2, data, stride), *out, cv::COLOR_YUV2BGR_YUYV); break;
    case PixelFormat::kUyvy: cv::cvtColor(cv::Mat(h, w, CV_8UC2, data, stride), *out, cv::COLOR_YUV2BGR_UYVY); break;
    case PixelFormat::kNv12: cv::cvtColor(cv::Mat(h * 3 / 2, w, CV_8UC1, data, stride), *out, cv::COLOR_YUV2BGR_NV12); break;
    case PixelFormat::kI420: cv::cvtColor(cv::Mat(h * 3 / 2, w, CV_8UC1, data, stride), *out, cv::COLOR_YUV2BGR_I420); break;
    // OpenCV names a Bayer pattern by its second row's second and third pixels: RGGB is its BayerBG.
    case PixelFormat::kBayerRggb8: cv::cvtColor(cv::Mat(h, w, CV_8UC1, data, stride), *out, cv::COLOR_BayerBG2BGR); break;
    case PixelFormat::kBayerBggr8: cv::cvtColor(cv::Mat(h, w, CV_8UC1, data, stride), *out, cv::COLOR_BayerRG2BGR); break;
    case PixelFormat::kBayerGrbg8: cv::cvtColor(cv::Mat(h, w, CV_8UC1, data, stride), *out, cv::COLOR_BayerGB2BGR); break;
    case PixelFormat::kBayerGbrg8: cv::cvtColor(cv::Mat(h, w, CV_8UC1, data, stride), *out, cv::COLOR_BayerGR2BGR); break;
    default: return Status(ErrorCode::kUnsupported, "pixel format cannot be converted");
  }
  return Status::ok();
}

}  // namespace

Result<EncodedImage> FrameEncoder::encode(const CapturedFrame& f) {
  const bool scaled = options_.scale < 1, jpeg = options_.encoding == "jpeg";
  if (!scaled && (!jpeg || f.format == PixelFormat::kJpeg) && (jpeg || f.format != PixelFormat::kJpeg))
    return EncodedImage{f.pixels, f.width, f.height, f.stride_bytes, f.format};  // as it came
  MVALIGN_RETURN_IF_ERROR(to_bgr(f, &bgr_));
  const cv::Mat* image = &bgr_;
  if (scaled) {
    cv::resize(bgr_, scaled_, cv::Size(), options_.scale, options_.scale, cv::INTER_AREA);
    image = &scaled_;
  }
  if (jpeg) {
    if (!cv::imencode(".jpg", *image, jpeg_, {cv::IMWRITE_JPEG_QUALITY, options_.jpeg_quality})) return Status(ErrorCode::kIo, "JPEG encoding failed");
    return EncodedImage{jpeg_, static_cast<std::uint32_t>(image->cols), static_cast<std::uint32_t>(image->rows), 0, PixelFormat::kJpeg};
  }
  if (!image->isContinuous()) {
    scaled_ = image->clone();
    image = &scaled_;
  }
  const PixelFormat out = image->channels() == 1 ? PixelFormat::kGray8 : PixelFormat::kBgr8;
  return EncodedImage{{image->data, image->total() * image->elemSize()}, static_cast<std::uint32_t>(image->cols), static_cast<std::uint32_t>(image->rows),
                      static_cast<std::uint32_t>(image->step[0]), out};
}

}  // namespace mvalign::capture
