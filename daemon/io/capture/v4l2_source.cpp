// `v4l2:/dev/videoN`: Video4Linux2 capture with mmap streaming: the driver's buffers are mapped
// once and handed out in place; each frame carries the driver's timestamp (v4l2_timing.hpp) and
// sequence number (gaps are frames the driver dropped).
#include <fcntl.h>
#include <linux/videodev2.h>
#include <poll.h>
#include <sys/ioctl.h>
#include <sys/mman.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>

#include "io/capture/frame_source.hpp"
#include "io/capture/v4l2_timing.hpp"
#include "io/transport/publisher.hpp"

namespace mvalign::capture {
namespace {

PixelFormat pixel_format_of(std::uint32_t fourcc) {
  switch (fourcc) {
    case V4L2_PIX_FMT_YUYV: return PixelFormat::kYuyv;
    case V4L2_PIX_FMT_UYVY: return PixelFormat::kUyvy;
    case V4L2_PIX_FMT_MJPEG:
    case V4L2_PIX_FMT_JPEG: return PixelFormat::kJpeg;
    case V4L2_PIX_FMT_GREY: return PixelFormat::kGray8;
    case V4L2_PIX_FMT_RGB24: return PixelFormat::kRgb8;
    case V4L2_PIX_FMT_BGR24: return PixelFormat::kBgr8;
    case V4L2_PIX_FMT_NV12: return PixelFormat::kNv12;
    case V4L2_PIX_FMT_YUV420: return PixelFormat::kI420;
    case V4L2_PIX_FMT_SRGGB8: return PixelFormat::kBayerRggb8;
    case V4L2_PIX_FMT_SBGGR8: return PixelFormat::kBayerBggr8;
    case V4L2_PIX_FMT_SGRBG8: return PixelFormat::kBayerGrbg8;
    case V4L2_PIX_FMT_SGBRG8: return PixelFormat::kBayerGbrg8;
    default: return PixelFormat::kUnknown;
  }
}

std::string fourcc_text(std::uint32_t f) {
  return {static_cast<char>(f & 0xff), static_cast<char>((f >> 8) & 0xff), static_cast<char>((f >> 16) & 0xff), static_cast<char>((f >> 24) & 0xff)};
}

int xioctl(int fd, unsigned long request, void* arg) {
  int r;
  do r = ioctl(fd, request, arg);
  while (r == -1 && errno == EINTR);
  return r;
}

class V4l2Source final : public CountingSource {
 public:
  V4l2Source(std::string device, SourceOptions o) : device_(std::move(device)), options_(std::move(o)) {}
  ~V4l2Source() override { close(); }

  Status open() override {
    close();
    fd_ = ::open(device_.c_str(), O_RDWR | O_NONBLOCK);
    if (fd_ < 0) return Status(errno == ENOENT ? ErrorCode::kNotFound : ErrorCode::kIo, "v4l2: " + device_ + ": " + std::strerror(errno));
    Status st = configure();
    if (st) st = start_stream();
    return opened(st);
  }

  Result<Pull> next(double timeout_s, CapturedFrame* frame) override {
    requeue();
    if (fd_ < 0) return Status(ErrorCode::kFailedPrecondition, "v4l2: " + device_ + " is not open");
    pollfd p{fd_, POLLIN, 0};
    const int r = poll(&p, 1, static_cast<int>(timeout_s * 1000));
    if (r < 0 && errno != EINTR) return Status(ErrorCode::kIo, "v4l2: " + device_ + ": poll: " + std::strerror(errno));
    if (r <= 0) return Pull::kTimeout;
    if (p.revents & (POLLERR | POLLHUP)) return Status(ErrorCode::kIo, "v4l2: " + device_ + " lost (unplugged?)");
    v4l2_buffer b{};
    b.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
    b.memory = V4L2_MEMORY_MMAP;
    if (xioctl(fd_, VIDIOC_DQBUF, &b) < 0) {
      if (errno == EAGAIN) return Pull::kTimeout;
      return Status(ErrorCode::kIo, "v4l2: " + device_ + ": VIDIOC_DQBUF: " + std::strerror(errno));
    }
    held_ = static_cast<int>(b.index);
    const std::int64_t arrival = transport::monotonic_ns();
    const V4l2BufferMeta meta{b.flags, static_cast<std::int64_t>(b.timestamp.tv_sec) * 1'000'000'000 + b.timestamp.tv_usec * 1000, b.sequence};
    const V4l2Exposure e = v4l2_exposure(meta, frame_interval_ns_);
    *frame = CapturedFrame{};
    frame->format = format_;
    frame->width = width_;
    frame->height = height_;
    frame->stride_bytes = stride_;
    frame->pixels = {static_cast<const std::uint8_t*>(buffers_[b.index].start), b.bytesused};
    frame->exposure_t_ns = e.start_t_ns;
    frame->clock = e.clock;
    frame->arrival_t_ns = arrival;
    frame->device_frame_id = b.sequence;
    frame->dropped_before = delivered(b.sequence);
    if (b.flags & V4L2_BUF_FLAG_ERROR) ++counters_.dropped;  // delivered, but the driver says it is damaged
    return Pull::kFrame;
  }

  void close() override {
    if (fd_ >= 0) {
      v4l2_buf_type type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
      xioctl(fd_, VIDIOC_STREAMOFF, &type);
    }
    for (const Mapped& m : buffers_) munmap(m.start, m.length);
    buffers_.clear();
    held_ = -1;
    if (fd_ >= 0) ::close(fd_);
    fd_ = -1;
  }

  bool live() const override { return true; }
  std::string describe() const override {
    return "v4l2: " + device_ + " (" + std::to_string(width_) + "x" + std::to_string(height_) + " " + fourcc_text(fourcc_) + ")";
  }

 private:
  struct Mapped {
    void* start;
    std::size_t length;
  };

  Status configure() {
    v4l2_capability cap{};
    if (xioctl(fd_, VIDIOC_QUERYCAP, &cap) < 0) return Status(ErrorCode::kUnsupported, "v4l2: " + device_ + " is not a V4L2 device");
    const std::uint32_t caps = (cap.capabilities & V4L2_CAP_DEVICE_CAPS) ? cap.device_caps : cap.capabilities;
    if (!(caps & V4L2_CAP_VIDEO_CAPTURE)) return Status(ErrorCode::kUnsupported, "v4l2: " + device_ + " does not capture video");
    if (!(caps & V4L2_CAP_STREAMING)) return Status(ErrorCode::kUnsupported, "v4l2: " + device_ + " cannot stream (mmap)");
    v4l2_format fmt{};
    fmt.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
    if (xioctl(fd_, VIDIOC_G_FMT, &fmt) < 0) return Status(ErrorCode::kIo, "v4l2: " + device_ + ": VIDIOC_G_FMT: " + std::strerror(errno));
    if (options_.width_px) fmt.fmt.pix.width = options_.width_px;
    if (options_.height_px) fmt.fmt.pix.height = options_.height_px;
    if (!options_.fourcc.empty()) fmt.fmt.pix.pixelformat = v4l2_fourcc(options_.fourcc[0], options_.fourcc[1], options_.fourcc[2], options_.fourcc[3]);
    if (xioctl(fd_, VIDIOC_S_FMT, &fmt) < 0) return Status(ErrorCode::kInvalidArgument, "v4l2: " + device_ + ": VIDIOC_S_FMT: " + std::strerror(errno));
    if (!options_.fourcc.empty() && fourcc_text(fmt.fmt.pix.pixelformat) != options_.fourcc)
      return Status(ErrorCode::kUnsupported, "v4l2: " + device_ + " does not offer " + options_.fourcc + " (it gives " + fourcc_text(fmt.fmt.pix.pixelformat) + ")");
    fourcc_ = fmt.fmt.pix.pixelformat;
    format_ = pixel_format_of(fourcc_);
    if (format_ == PixelFormat::kUnknown) return Status(ErrorCode::kUnsupported, "v4l2: " + device_ + ": pixel format " + fourcc_text(fourcc_) + " is not one we publish");
    width_ = fmt.fmt.pix.width;
    height_ = fmt.fmt.pix.height;
    stride_ = format_ == PixelFormat::kJpeg ? 0 : fmt.fmt.pix.bytesperline;
    v4l2_streamparm parm{};
    parm.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
    if (xioctl(fd_, VIDIOC_G_PARM, &parm) == 0 && parm.parm.capture.timeperframe.denominator > 0)
      frame_interval_ns_ = static_cast<std::int64_t>(1e9 * parm.parm.capture.timeperframe.numerator / parm.parm.capture.timeperframe.denominator);
    return Status::ok();
  }

  Status start_stream() {
    v4l2_requestbuffers req{};
    req.count = static_cast<std::uint32_t>(options_.buffers);
    req.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
    req.memory = V4L2_MEMORY_MMAP;
    if (xioctl(fd_, VIDIOC_REQBUFS, &req) < 0 || req.count < 2) return Status(ErrorCode::kIo, "v4l2: " + device_ + ": cannot get mmap buffers");
    for (std::uint32_t i = 0; i < req.count; ++i) {
      v4l2_buffer b{};
      b.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
      b.memory = V4L2_MEMORY_MMAP;
      b.index = i;
      if (xioctl(fd_, VIDIOC_QUERYBUF, &b) < 0) return Status(ErrorCode::kIo, "v4l2: " + device_ + ": VIDIOC_QUERYBUF: " + std::strerror(errno));
      void* p = mmap(nullptr, b.length, PROT_READ | PROT_WRITE, MAP_SHARED, fd_, b.m.offset);
      if (p == MAP_FAILED) return Status(ErrorCode::kIo, "v4l2: " + device_ + ": mmap: " + std::strerror(errno));
      buffers_.push_back({p, b.length});
      if (xioctl(fd_, VIDIOC_QBUF, &b) < 0) return Status(ErrorCode::kIo, "v4l2: " + device_ + ": VIDIOC_QBUF: " + std::strerror(errno));
    }
    v4l2_buf_type type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
    if (xioctl(fd_, VIDIOC_STREAMON, &type) < 0) return Status(ErrorCode::kIo, "v4l2: " + device_ + ": VIDIOC_STREAMON: " + std::strerror(errno));
    return Status::ok();
  }

  // The buffer handed out last goes back to the driver.
  void requeue() {
    if (held_ < 0 || fd_ < 0) return;
    v4l2_buffer b{};
    b.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
    b.memory = V4L2_MEMORY_MMAP;
    b.index = static_cast<std::uint32_t>(held_);
    xioctl(fd_, VIDIOC_QBUF, &b);
    held_ = -1;
  }

  std::string device_;
  SourceOptions options_;
  int fd_ = -1, held_ = -1;
  std::vector<Mapped> buffers_;
  std::uint32_t fourcc_ = 0, width_ = 0, height_ = 0, stride_ = 0;
  PixelFormat format_ = PixelFormat::kUnknown;
  std::int64_t frame_interval_ns_ = 0;
};

}  // namespace

Result<std::unique_ptr<FrameSource>> make_v4l2_source(const std::string& device, const SourceOptions& options) {
  return std::unique_ptr<FrameSource>(new V4l2Source(device, options));
}

}  // namespace mvalign::capture
