// TRC (OpenSim / Motion Analysis track row column): labelled 3D points over time, tab separated.
#pragma once

#include <filesystem>

#include "core/sequence.hpp"
#include "core/status.hpp"

namespace mvalign {

struct PointTableOptions {
  std::string units = "auto";     // "auto" (from the file, else guessed from stature), "m", "mm", ...
  std::string up_axis = "auto";   // "auto" (largest per-frame spread), "X", "Y" or "Z"
};

Result<MarkerSequence> parse_trc(std::string_view text, std::string_view name,
                                 const PointTableOptions& options = {});
Result<MarkerSequence> read_trc(const std::filesystem::path& path, const PointTableOptions& options = {});
// Writes metres, Z up, the names of `markers` (canonical joints included).
std::string write_trc(const MarkerSequence& markers, std::string_view file_name);

// Converts points in file units and axes to metres, Z up, following `options` and what the
// file stated (`stated_units` may be empty). Records the choices in markers->source.
Status normalise_point_table(MarkerSequence* markers, std::string_view stated_units,
                             const PointTableOptions& options);

}  // namespace mvalign
