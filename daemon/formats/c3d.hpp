// C3D (www.c3d.org) as Vicon, Qualisys and Motion Analysis write it: Intel, DEC and MIPS
// processor formats, integer and float storage, scale factors, the parameter section, residuals
// and invalid samples. Analog data is skipped (bounds-checked) and its layout reported.
#pragma once

#include <filesystem>
#include <map>
#include <string>
#include <string_view>
#include <vector>

#include "core/sequence.hpp"
#include "core/status.hpp"

namespace mvalign {

struct C3dParameter {
  int type = 0;                    // -1 char, 1 byte, 2 int16, 4 float
  std::vector<int> dims;
  std::vector<double> numbers;     // for numeric types, in file order
  std::vector<std::string> strings;  // for char arrays: one per column, trailing spaces trimmed
};

struct C3dFile {
  MarkerSequence markers;          // positions in metres
  std::string processor;           // "intel", "dec", "mips"
  bool float_storage = false;
  double point_scale = 0;          // POINT:SCALE as stored (negative for float storage)
  int analog_channels = 0;
  double analog_rate_hz = 0;
  std::int64_t last_frame = 0;
  // Every parameter as "GROUP:NAME".
  std::map<std::string, C3dParameter> parameters;
};

struct C3dReadOptions {
  bool allow_truncated = false;    // true: keep the complete frames of a truncated file (warned)
};

Result<C3dFile> parse_c3d(std::string_view bytes, std::string_view name,
                          const C3dReadOptions& options = {});
Result<C3dFile> read_c3d(const std::filesystem::path& path, const C3dReadOptions& options = {});

struct C3dWriteOptions {
  bool float_storage = true;
  double integer_scale_mm = 0.1;     // POINT:SCALE for integer storage [mm per count]
  std::string processor = "intel";   // "intel", "dec" or "mips"
};

// Writes markers in millimetres, readable by any C3D tool.
std::string write_c3d(const MarkerSequence& markers, const C3dWriteOptions& options = {});

}  // namespace mvalign
