#include "formats/trc.hpp"

#include <cmath>
#include <cstdio>

#include "core/numeric.hpp"
#include "formats/file_bytes.hpp"
#include "formats/text/delimited.hpp"
#include "formats/units.hpp"

namespace mvalign {

Status normalise_point_table(MarkerSequence* m, std::string_view stated_units, const PointTableOptions& options) {
  // Up axis: a standing person is taller than wide, so the axis of largest spread within a frame
  // (averaged over frames) is vertical.
  int up = 2;
  if (options.up_axis == "auto") {
    Eigen::Vector3d spread = Eigen::Vector3d::Zero();
    int used = 0;
    const int step = std::max(1, m->frame_count / 50);
    for (int f = 0; f < m->frame_count; f += step) {
      Eigen::Vector3d lo = Eigen::Vector3d::Constant(1e300), hi = -lo;
      int n = 0;
      for (int i = 0; i < m->marker_count(); ++i)
        if (m->valid[m->at(f, i)]) { lo = lo.cwiseMin(m->position_m[m->at(f, i)]); hi = hi.cwiseMax(m->position_m[m->at(f, i)]); ++n; }
      if (n >= 2) { spread += hi - lo; ++used; }
    }
    if (used > 0) spread.maxCoeff(&up);
    m->source.notes += std::string(m->source.notes.empty() ? "" : "; ") + "up axis " + "XYZ"[up] + " (largest spread of the body)";
  } else if (options.up_axis == "X" || options.up_axis == "Y" || options.up_axis == "Z") {
    up = options.up_axis[0] - 'X';
  } else {
    return invalid_argument("up axis '" + options.up_axis + "' must be auto, X, Y or Z");
  }
  m->source.up_axis = std::string(1, "XYZ"[up]);
  // Cyclic permutation keeps the frame right-handed: the up axis becomes Z.
  for (auto& p : m->position_m) p = Eigen::Vector3d(p[(up + 1) % 3], p[(up + 2) % 3], p[up]);

  std::string unit = options.units;
  if (unit == "auto") {
    if (!stated_units.empty() && metres_per_unit(stated_units)) {
      unit = std::string(stated_units);
    } else {
      double stature = 0;
      for (int f = 0; f < m->frame_count && stature == 0; ++f) {
        double lo = 1e300, hi = -1e300;
        for (int i = 0; i < m->marker_count(); ++i)
          if (m->valid[m->at(f, i)]) { lo = std::min(lo, m->position_m[m->at(f, i)].z()); hi = std::max(hi, m->position_m[m->at(f, i)].z()); }
        if (hi > lo) stature = hi - lo;
      }
      unit = guess_length_unit(stature);
      m->source.notes += "; unit '" + unit + "' guessed from the performer's height";
    }
  }
  const std::optional<double> scale = metres_per_unit(unit);
  if (!scale) return invalid_argument("unknown length unit '" + unit + "'");
  m->source.units = unit;
  for (auto& p : m->position_m) p *= *scale;
  return Status::ok();
}

Result<MarkerSequence> parse_trc(std::string_view text, std::string_view name, const PointTableOptions& options) {
  const std::string where(name);
  const std::vector<std::string_view> lines = text::split_lines(text);
  auto fail = [&](int line, const std::string& what) {
    return Result<MarkerSequence>(parse_error(where + ":" + std::to_string(line) + ": " + what));
  };
  if (lines.size() < 5 || !lines[0].starts_with("PathFileType")) return fail(1, "expected 'PathFileType' header: not a TRC file");
  const auto keys = text::split_fields(lines[1], '\t');
  const auto vals = text::split_fields(lines[2], '\t');
  MarkerSequence m;
  m.source.path = where;
  m.source.format = "trc";
  std::string units;
  double declared_frames = -1;
  for (std::size_t i = 0; i < keys.size() && i < vals.size(); ++i) {
    const std::string_view k = text::trim(keys[i]);
    double v = 0;
    if (k == "DataRate" && text::parse_double(vals[i], &v)) m.rate_hz = v;
    if (k == "NumFrames" && text::parse_double(vals[i], &v)) declared_frames = v;
    if (k == "Units") units = std::string(text::trim(vals[i]));
  }
  if (!(m.rate_hz > 0)) return fail(3, "DataRate is missing or not positive");
  // Row 4: "Frame#  Time  name1 <tab> <tab> name2 ...": each name heads three columns.
  const auto head = text::split_fields(lines[3], '\t');
  for (std::size_t i = 2; i < head.size(); i += 3) {
    const std::string_view n = text::trim(head[i]);
    if (n.empty()) {
      if (i + 1 >= head.size()) break;
      return fail(4, "column " + std::to_string(i + 1) + " should name a marker");
    }
    m.names.emplace_back(n);
  }
  if (m.names.empty()) return fail(4, "no marker names");
  std::vector<std::vector<double>> rows;
  std::vector<double> frame_numbers;
  for (std::size_t li = 5; li < lines.size(); ++li) {
    if (text::trim(lines[li]).empty()) continue;
    const auto f = text::split_fields(lines[li], '\t');
    double frame = 0;
    if (!text::parse_double(f[0], &frame) || !to_integer<std::int64_t>(frame, -1e15, 1e15))
      return fail(static_cast<int>(li + 1), "first column is not a frame number");
    double time_s = 0;
    if (f.size() > 1 && !text::trim(f[1]).empty() && !text::parse_double(f[1], &time_s))
      return fail(static_cast<int>(li + 1), "column 2: '" + std::string(f[1]) + "' is not a time");
    std::vector<double> row(m.names.size() * 3, std::nan(""));
    for (std::size_t c = 2; c < f.size() && c - 2 < row.size(); ++c) {
      double v = 0;
      if (text::trim(f[c]).empty()) continue;  // gap
      if (!text::parse_double(f[c], &v))
        return fail(static_cast<int>(li + 1), "column " + std::to_string(c + 1) + ": '" + std::string(f[c]) + "' is not a number");
      row[c - 2] = v;
    }
    rows.push_back(std::move(row));
    frame_numbers.push_back(frame);
  }
  if (const auto declared = to_integer<long>(declared_frames, 0, 1e12); declared && static_cast<std::size_t>(*declared) != rows.size())
    m.source.warnings.push_back("header says " + std::to_string(*declared) + " frames, file has " +
                                std::to_string(rows.size()));
  m.first_frame = frame_numbers.empty() ? 1 : *to_integer<std::int64_t>(frame_numbers[0]);
  m.resize(static_cast<int>(rows.size()));
  for (int f = 0; f < m.frame_count; ++f)
    for (int i = 0; i < m.marker_count(); ++i) {
      const double* p = rows[static_cast<std::size_t>(f)].data() + 3 * i;
      if (std::isnan(p[0]) || std::isnan(p[1]) || std::isnan(p[2])) continue;
      m.position_m[m.at(f, i)] = {p[0], p[1], p[2]};
      m.valid[m.at(f, i)] = 1;
    }
  if (Status st = normalise_point_table(&m, units, options); !st) return st.with_context(where);
  return m;
}

Result<MarkerSequence> read_trc(const std::filesystem::path& path, const PointTableOptions& options) {
  return parse_file(path, [&](std::string_view text, std::string_view name) { return parse_trc(text, name, options); });
}

std::string write_trc(const MarkerSequence& m, std::string_view file_name) {
  std::string out;
  char buf[128];
  out += "PathFileType\t4\t(X/Y/Z)\t" + std::string(file_name) + "\n";
  out += "DataRate\tCameraRate\tNumFrames\tNumMarkers\tUnits\tOrigDataRate\tOrigDataStartFrame\tOrigNumFrames\n";
  std::snprintf(buf, sizeof buf, "%g\t%g\t%d\t%d\tm\t%g\t1\t%d\n", m.rate_hz, m.rate_hz, m.frame_count,
                m.marker_count(), m.rate_hz, m.frame_count);
  out += buf;
  out += "Frame#\tTime";
  for (const auto& n : m.names) out += "\t" + n + "\t\t";
  out += "\n\t";
  for (int i = 0; i < m.marker_count(); ++i) {
    std::snprintf(buf, sizeof buf, "\tX%d\tY%d\tZ%d", i + 1, i + 1, i + 1);
    out += buf;
  }
  out += "\n\n";
  for (int f = 0; f < m.frame_count; ++f) {
    std::snprintf(buf, sizeof buf, "%d\t%.6f", f + 1, f / m.rate_hz);
    out += buf;
    for (int i = 0; i < m.marker_count(); ++i) {
      const std::size_t k = m.at(f, i);
      if (!m.valid[k]) { out += "\t\t\t"; continue; }
      const Eigen::Vector3d& p = m.position_m[k];
      std::snprintf(buf, sizeof buf, "\t%.6f\t%.6f\t%.6f", p.x(), p.y(), p.z());
      out += buf;
    }
    out += "\n";
  }
  return out;
}

}  // namespace mvalign
