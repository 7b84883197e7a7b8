// Reading whole files for the parsers, which all work on in-memory bytes (and so can be fuzzed).
#pragma once

#include <filesystem>
#include <string>
#include <string_view>

#include "core/status.hpp"

namespace mvalign {

// The file's bytes; refuses files over `max_bytes` (default 4 GiB) with a clear error.
Result<std::string> read_file_bytes(const std::filesystem::path& path,
                                    std::uintmax_t max_bytes = 4ull << 30);

// A file read whole and handed to a text parser as parse(bytes, the path as its name): every
// reader is its parser plus this.
template <class Parse>
auto parse_file(const std::filesystem::path& path, Parse parse) -> decltype(parse(std::string_view(), std::string_view())) {
  Result<std::string> bytes = read_file_bytes(path);
  if (!bytes) return bytes.status();
  return parse(std::string_view(*bytes), std::string_view(path.string()));
}

// At most the first `max_bytes` of a file: enough to recognise its kind without reading it all.
Result<std::string> read_file_head(const std::filesystem::path& path, std::size_t max_bytes = 64 * 1024);

// Writes atomically: to `path`.tmp, then renames, so a crash never leaves half a file.
Status write_file_atomic(const std::filesystem::path& path, std::string_view bytes);

// Lower-cased extension without the dot: "c3d", "bvh", "qca.txt" for double extensions we know.
std::string file_kind_extension(const std::filesystem::path& path);

}  // namespace mvalign
