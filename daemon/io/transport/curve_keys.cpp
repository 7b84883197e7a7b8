#include "io/transport/curve_keys.hpp"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <zmq.h>

namespace mvalign::transport {
namespace {

// The quoted value of `name = "..."` on a line of the file, if the line sets it.
std::optional<std::string> value_of(const std::string& line, std::string_view name) {
  const std::size_t at = line.find_first_not_of(" \t");
  if (at == std::string::npos || line.compare(at, name.size(), name) != 0) return std::nullopt;
  const std::size_t q0 = line.find('"', at + name.size()), q1 = q0 == std::string::npos ? q0 : line.find('"', q0 + 1);
  if (q1 == std::string::npos) return std::nullopt;
  return line.substr(q0 + 1, q1 - q0 - 1);
}

}  // namespace

std::string z85_of(std::string_view key32) {
  if (key32.size() != 32) return "";
  char text[41];
  if (!zmq_z85_encode(text, reinterpret_cast<const std::uint8_t*>(key32.data()), 32)) return "";
  return text;
}

std::string key_of_z85(std::string_view text) {
  if (text.size() != 40) return "";
  std::string key(32, '\0');
  const std::string copy(text);
  if (!zmq_z85_decode(reinterpret_cast<std::uint8_t*>(key.data()), copy.c_str())) return "";
  return key;
}

bool is_z85_key(std::string_view text) { return !key_of_z85(text).empty(); }

std::optional<CurveKeyPair> new_key_pair() {
  char pub[41], sec[41];
  if (!zmq_has("curve") || zmq_curve_keypair(pub, sec) != 0) return std::nullopt;
  return CurveKeyPair{pub, sec};
}

Result<CurveKeyPair> read_key_file(const std::string& path) {
  struct stat st{};
  if (stat(path.c_str(), &st) != 0) return Status(ErrorCode::kNotFound, path + ": " + std::strerror(errno));
  if (st.st_mode & (S_IRWXG | S_IRWXO)) {
    char mode[8];
    std::snprintf(mode, sizeof mode, "%04o", static_cast<unsigned>(st.st_mode & 07777));
    return Status(ErrorCode::kFailedPrecondition, path + ": a secret key file that its group or others can read or write (mode " + mode + "): chmod 600 " + path);
  }
  std::ifstream in(path);
  if (!in) return Status(ErrorCode::kIo, path + ": cannot be read");
  CurveKeyPair keys;
  int line_no = 0;
  for (std::string line; std::getline(in, line);) {
    ++line_no;
    for (auto [name, field] : {std::pair<std::string_view, std::string*>{"public-key", &keys.public_z85}, {"secret-key", &keys.secret_z85}})
      if (std::optional<std::string> v = value_of(line, name)) {
        if (!is_z85_key(*v)) return parse_error(path + ":" + std::to_string(line_no) + ": " + std::string(name) + " is not 40 Z85 characters");
        *field = *v;
      }
  }
  if (keys.secret_z85.empty()) return parse_error(path + ": no secret-key = \"...\" line");
  return keys;
}

Status write_key_file(const std::string& path, const CurveKeyPair& keys) {
  const int fd = open(path.c_str(), O_WRONLY | O_CREAT | O_EXCL, 0600);
  if (fd < 0) return Status(ErrorCode::kIo, path + ": " + std::strerror(errno));
  const std::string text = "# CURVE key pair (mvalign): keep this file private\npublic-key = \"" + keys.public_z85 + "\"\nsecret-key = \"" + keys.secret_z85 + "\"\n";
  const bool ok = write(fd, text.data(), text.size()) == static_cast<ssize_t>(text.size());
  const int err = errno;
  close(fd);
  if (!ok) return Status(ErrorCode::kIo, path + ": " + std::strerror(err));
  return Status::ok();
}

}  // namespace mvalign::transport
