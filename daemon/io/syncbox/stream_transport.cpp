// Byte-stream transports: serial ports, TCP and Unix sockets, all file descriptors under poll().
#include <arpa/inet.h>
#include <fcntl.h>
#include <netdb.h>
#include <poll.h>
#include <sys/socket.h>
#include <sys/un.h>
#include <termios.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cstring>
#include <thread>

#include "io/syncbox/byte_transport.hpp"

namespace mvalign {
namespace {

Status io_error(const std::string& what, const std::string& where) {
  return {ErrorCode::kIo, where + ": " + what + ": " + std::strerror(errno)};
}

class FdTransport final : public ByteTransport {
 public:
  FdTransport(int fd, std::string name, bool socket) : fd_(fd), name_(std::move(name)), socket_(socket) {}
  ~FdTransport() override { ::close(fd_); }

  Status write(std::span<const std::uint8_t> bytes, int timeout_ms) override {
    std::size_t done = 0;
    while (done < bytes.size()) {
      pollfd p{fd_, POLLOUT, 0};
      const int r = ::poll(&p, 1, timeout_ms);
      if (r < 0 && errno == EINTR) continue;
      if (r < 0) return io_error("poll", name_);
      if (r == 0) return {ErrorCode::kIo, name_ + ": write timed out after " + std::to_string(timeout_ms) + " ms"};
      // a socket whose peer left must not raise SIGPIPE: the error is returned instead
      const ssize_t n = socket_ ? ::send(fd_, bytes.data() + done, bytes.size() - done, MSG_NOSIGNAL)
                                : ::write(fd_, bytes.data() + done, bytes.size() - done);
      if (n < 0 && (errno == EINTR || errno == EAGAIN)) continue;
      if (n < 0) return io_error("write", name_);
      done += static_cast<std::size_t>(n);
    }
    return Status::ok();
  }

  Result<std::size_t> read(std::span<std::uint8_t> buf, int timeout_ms) override {
    pollfd p{fd_, POLLIN, 0};
    const int r = ::poll(&p, 1, timeout_ms);
    if (r < 0 && errno == EINTR) return std::size_t{0};
    if (r < 0) return io_error("poll", name_);
    if (r == 0) return std::size_t{0};
    const ssize_t n = ::read(fd_, buf.data(), buf.size());
    if (n < 0 && (errno == EINTR || errno == EAGAIN)) return std::size_t{0};
    if (n < 0) return io_error("read", name_);
    if (n == 0) return Status{ErrorCode::kIo, name_ + ": closed by the other end"};
    return static_cast<std::size_t>(n);
  }

  std::string describe() const override { return name_; }

 private:
  int fd_;
  std::string name_;
  bool socket_;
};

Result<std::unique_ptr<ByteTransport>> open_serial(const std::string& path, const std::string& name) {
  const int fd = ::open(path.c_str(), O_RDWR | O_NOCTTY | O_CLOEXEC);
  if (fd < 0) return io_error("open", name);
  termios t{};
  if (::tcgetattr(fd, &t) == 0) {  // a tty: raw bytes at 115200 8N1 (a pipe or pty pair is used as it is)
    ::cfmakeraw(&t);
    ::cfsetispeed(&t, B115200);
    ::cfsetospeed(&t, B115200);
    t.c_cc[VMIN] = 0;
    t.c_cc[VTIME] = 0;
    ::tcsetattr(fd, TCSANOW, &t);
  }
  return std::unique_ptr<ByteTransport>(new FdTransport(fd, name, false));
}

Result<std::unique_ptr<ByteTransport>> open_tcp(const std::string& host_port, const std::string& name) {
  const auto colon = host_port.rfind(':');
  if (colon == std::string::npos) return invalid_argument(name + ": expected tcp:HOST:PORT");
  addrinfo hints{};
  hints.ai_family = AF_UNSPEC;
  hints.ai_socktype = SOCK_STREAM;
  addrinfo* found = nullptr;
  if (const int rc = ::getaddrinfo(host_port.substr(0, colon).c_str(), host_port.substr(colon + 1).c_str(), &hints, &found); rc != 0)
    return Status{ErrorCode::kNotFound, name + ": " + ::gai_strerror(rc)};
  int fd = -1;
  for (addrinfo* a = found; a && fd < 0; a = a->ai_next) {
    fd = ::socket(a->ai_family, a->ai_socktype | SOCK_CLOEXEC, a->ai_protocol);
    if (fd >= 0 && ::connect(fd, a->ai_addr, a->ai_addrlen) != 0) {
      ::close(fd);
      fd = -1;
    }
  }
  ::freeaddrinfo(found);
  if (fd < 0) return io_error("connect", name);
  return std::unique_ptr<ByteTransport>(new FdTransport(fd, name, true));
}

Result<std::unique_ptr<ByteTransport>> open_unix(const std::string& path, const std::string& name) {
  sockaddr_un addr{};
  if (path.size() >= sizeof addr.sun_path) return invalid_argument(name + ": path too long");
  addr.sun_family = AF_UNIX;
  std::memcpy(addr.sun_path, path.c_str(), path.size() + 1);
  const int fd = ::socket(AF_UNIX, SOCK_STREAM | SOCK_CLOEXEC, 0);
  if (fd < 0) return io_error("socket", name);
  if (::connect(fd, reinterpret_cast<const sockaddr*>(&addr), sizeof addr) != 0) {
    const Status s = io_error("connect", name);
    ::close(fd);
    return s;
  }
  return std::unique_ptr<ByteTransport>(new FdTransport(fd, name, true));
}

}  // namespace

Result<std::unique_ptr<ByteTransport>> open_stream_transport(const std::string& spec) {
  const auto colon = spec.find(':');
  const std::string kind = spec.substr(0, colon), rest = colon == std::string::npos ? "" : spec.substr(colon + 1);
  if (rest.empty()) return invalid_argument("sync box transport '" + spec + "': nothing after '" + kind + ":'");
  if (kind == "serial") return open_serial(rest, spec);
  if (kind == "tcp") return open_tcp(rest, spec);
  if (kind == "unix") return open_unix(rest, spec);
  return invalid_argument("sync box transport '" + spec + "': expected usb[:VID:PID], serial:PATH, tcp:HOST:PORT or unix:PATH");
}

std::unique_ptr<ByteTransport> adopt_fd_transport(int fd, std::string name) {
  int type = 0;
  socklen_t len = sizeof type;
  const bool socket = ::getsockopt(fd, SOL_SOCKET, SO_TYPE, &type, &len) == 0;
  return std::unique_ptr<ByteTransport>(new FdTransport(fd, std::move(name), socket));
}

namespace {
bool is_usb(const std::string& spec) { return spec == "usb" || spec.rfind("usb:", 0) == 0; }

// No events: the wait is the retry period.
class TimerArrival final : public DeviceArrival {
 public:
  bool wait(int timeout_ms) override {
    std::this_thread::sleep_for(std::chrono::milliseconds(timeout_ms));
    return false;
  }
  bool hotplug() const override { return false; }
};
}  // namespace

Result<std::unique_ptr<ByteTransport>> open_byte_transport(const std::string& spec) {
  if (is_usb(spec)) return open_usb_transport(spec);
  return open_stream_transport(spec);
}

std::unique_ptr<DeviceArrival> watch_arrivals(const std::string& spec) {
  if (is_usb(spec))
    if (std::unique_ptr<DeviceArrival> usb = watch_usb_arrivals(spec)) return usb;
  return std::make_unique<TimerArrival>();
}

}  // namespace mvalign
