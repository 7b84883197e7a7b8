// Labelled 3D points (markers or joints) as CSV:
//   # units: mm            optional comment lines: "units:", "up:", "rate_hz:"
//   time_s,LASI_x,LASI_y,LASI_z,...     (or "frame" as the first column; then rate_hz is needed)
// Empty cells or NaN are gaps. Separator ',', ';' or tab.
#pragma once

#include <filesystem>

#include "core/sequence.hpp"
#include "core/status.hpp"
#include "formats/trc.hpp"

namespace mvalign {

Result<MarkerSequence> parse_point_csv(std::string_view text, std::string_view name,
                                       const PointTableOptions& options = {});
Result<MarkerSequence> read_point_csv(const std::filesystem::path& path, const PointTableOptions& options = {});
// Metres, Z up, time_s first.
std::string write_point_csv(const MarkerSequence& markers);

}  // namespace mvalign
