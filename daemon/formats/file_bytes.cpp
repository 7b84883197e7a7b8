#include "formats/file_bytes.hpp"

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <fstream>

namespace mvalign {

Result<std::string> read_file_bytes(const std::filesystem::path& path, std::uintmax_t max_bytes) {
  std::error_code ec;
  if (std::filesystem::is_directory(path, ec))
    return Status(ErrorCode::kInvalidArgument, path.string() + ": is a folder, expected a file");
  const std::uintmax_t size = std::filesystem::file_size(path, ec);
  if (ec) return Status(ErrorCode::kNotFound, path.string() + ": " + ec.message());
  if (size > max_bytes)
    return Status(ErrorCode::kInvalidArgument,
                  path.string() + ": " + std::to_string(size) + " bytes is larger than the " +
                      std::to_string(max_bytes) + " bytes this reader accepts");
  std::ifstream in(path, std::ios::binary);
  if (!in) return Status(ErrorCode::kIo, path.string() + ": cannot open: " + std::strerror(errno));
  std::string bytes(static_cast<std::size_t>(size), '\0');
  in.read(bytes.data(), static_cast<std::streamsize>(size));
  if (static_cast<std::uintmax_t>(in.gcount()) != size)
    return Status(ErrorCode::kIo, path.string() + ": short read");
  return bytes;
}

Result<std::string> read_file_head(const std::filesystem::path& path, std::size_t max_bytes) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return Status(ErrorCode::kIo, path.string() + ": cannot open: " + std::strerror(errno));
  std::string bytes(max_bytes, '\0');
  in.read(bytes.data(), static_cast<std::streamsize>(max_bytes));
  bytes.resize(static_cast<std::size_t>(in.gcount()));
  return bytes;
}

Status write_file_atomic(const std::filesystem::path& path, std::string_view bytes) {
  std::filesystem::path tmp = path;
  tmp += ".tmp";
  {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    if (!out) return Status(ErrorCode::kIo, tmp.string() + ": cannot create: " + std::strerror(errno));
    out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
    out.flush();
    if (!out) return Status(ErrorCode::kIo, tmp.string() + ": write failed: " + std::strerror(errno));
  }
  std::error_code ec;
  std::filesystem::rename(tmp, path, ec);
  if (ec) return Status(ErrorCode::kIo, path.string() + ": cannot rename into place: " + ec.message());
  return Status::ok();
}

std::string file_kind_extension(const std::filesystem::path& path) {
  std::string name = path.filename().string();
  std::transform(name.begin(), name.end(), name.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  for (std::string_view dbl : {".qca.txt"})
    if (name.size() > dbl.size() && name.ends_with(dbl)) return std::string(dbl.substr(1));
  const auto dot = name.rfind('.');
  return dot == std::string::npos ? std::string() : name.substr(dot + 1);
}

}  // namespace mvalign
