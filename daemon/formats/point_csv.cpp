#include "formats/point_csv.hpp"

#include <cmath>
#include <cstdio>

#include "formats/file_bytes.hpp"
#include "formats/text/delimited.hpp"

namespace mvalign {

Result<MarkerSequence> parse_point_csv(std::string_view text, std::string_view name, const PointTableOptions& options) {
  const std::string where(name);
  auto fail = [&](std::size_t line, const std::string& what) {
    return Result<MarkerSequence>(parse_error(where + ":" + std::to_string(line) + ": " + what));
  };
  const auto lines = text::split_lines(text);
  MarkerSequence m;
  m.source.path = where;
  m.source.format = "csv";
  std::string units;
  PointTableOptions opts = options;
  std::size_t li = 0;
  for (; li < lines.size() && (lines[li].starts_with("#") || text::trim(lines[li]).empty()); ++li) {
    std::string_view c = text::trim(lines[li].substr(lines[li].empty() ? 0 : 1));
    auto value_of = [&](std::string_view key) -> std::string_view {
      return c.starts_with(key) ? text::trim(c.substr(key.size())) : std::string_view();
    };
    if (auto v = value_of("units:"); !v.empty()) units = std::string(v);
    if (auto v = value_of("up:"); !v.empty() && opts.up_axis == "auto") opts.up_axis = std::string(v);
    if (auto v = value_of("rate_hz:"); !v.empty()) text::parse_double(v, &m.rate_hz);
  }
  if (li >= lines.size()) return fail(li, "no header row");
  const char sep = text::guess_separator(lines[li]);
  const auto header = text::split_fields(lines[li], sep);
  const std::string_view first = text::trim(header[0]);
  const bool by_time = first == "time_s" || first == "time" || first == "Time";
  if (!by_time && first != "frame" && first != "Frame") return fail(li + 1, "first column must be time_s or frame, not '" + std::string(first) + "'");
  if ((header.size() - 1) % 3 != 0) return fail(li + 1, "after the first column, columns must come in x, y, z triples");
  for (std::size_t c = 1; c < header.size(); c += 3) {
    std::string_view x = text::trim(header[c]);
    if (!x.ends_with("_x") || text::trim(header[c + 1]) != std::string(x.substr(0, x.size() - 2)) + "_y" ||
        text::trim(header[c + 2]) != std::string(x.substr(0, x.size() - 2)) + "_z")
      return fail(li + 1, "columns " + std::to_string(c + 1) + "-" + std::to_string(c + 3) + " must be NAME_x, NAME_y, NAME_z");
    m.names.emplace_back(x.substr(0, x.size() - 2));
  }
  std::vector<double> times;
  std::vector<double> values;
  for (++li; li < lines.size(); ++li) {
    if (text::trim(lines[li]).empty()) continue;
    const auto f = text::split_fields(lines[li], sep);
    if (f.size() != header.size())
      return fail(li + 1, std::to_string(f.size()) + " fields, header has " + std::to_string(header.size()));
    double t = 0;
    if (!text::parse_double(f[0], &t) || std::isnan(t)) return fail(li + 1, "first column is not a number");
    times.push_back(t);
    for (std::size_t c = 1; c < f.size(); ++c) {
      double v = std::nan("");
      if (!text::trim(f[c]).empty() && !text::parse_double(f[c], &v))
        return fail(li + 1, "column " + std::to_string(c + 1) + ": '" + std::string(f[c]) + "' is not a number");
      values.push_back(v);
    }
  }
  if (times.empty()) return fail(li, "no data rows");
  if (by_time) {
    if (times.size() >= 2) {
      const double dt = (times.back() - times.front()) / static_cast<double>(times.size() - 1);
      if (!(dt > 0)) return fail(li, "time_s does not increase");
      if (m.rate_hz <= 0) m.rate_hz = 1.0 / dt;
    }
  }
  if (!(m.rate_hz > 0)) return fail(li, "no rate: give '# rate_hz: N' or a time_s column with two or more rows");
  m.resize(static_cast<int>(times.size()));
  const std::size_t stride = m.names.size() * 3;
  for (int f = 0; f < m.frame_count; ++f)
    for (int i = 0; i < m.marker_count(); ++i) {
      const double* p = values.data() + static_cast<std::size_t>(f) * stride + 3 * static_cast<std::size_t>(i);
      if (std::isnan(p[0]) || std::isnan(p[1]) || std::isnan(p[2])) continue;
      m.position_m[m.at(f, i)] = {p[0], p[1], p[2]};
      m.valid[m.at(f, i)] = 1;
    }
  if (Status st = normalise_point_table(&m, units, opts); !st) return st.with_context(where);
  return m;
}

Result<MarkerSequence> read_point_csv(const std::filesystem::path& path, const PointTableOptions& options) {
  return parse_file(path, [&](std::string_view text, std::string_view name) { return parse_point_csv(text, name, options); });
}

std::string write_point_csv(const MarkerSequence& m) {
  std::string out = "# units: m\n# up: Z\n";
  char buf[96];
  std::snprintf(buf, sizeof buf, "# rate_hz: %.9g\ntime_s", m.rate_hz);
  out += buf;
  for (const auto& n : m.names) out += "," + n + "_x," + n + "_y," + n + "_z";
  out += "\n";
  for (int f = 0; f < m.frame_count; ++f) {
    std::snprintf(buf, sizeof buf, "%.6f", f / m.rate_hz);
    out += buf;
    for (int i = 0; i < m.marker_count(); ++i) {
      const std::size_t k = m.at(f, i);
      if (!m.valid[k]) { out += ",,,"; continue; }
      std::snprintf(buf, sizeof buf, ",%.6f,%.6f,%.6f", m.position_m[k].x(), m.position_m[k].y(), m.position_m[k].z());
      out += buf;
    }
    out += "\n";
  }
  return out;
}

}  // namespace mvalign
