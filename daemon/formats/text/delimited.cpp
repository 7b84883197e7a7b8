#include "formats/text/delimited.hpp"

#include <charconv>
#include <cmath>
#include <string>

namespace mvalign::text {

std::vector<std::string_view> split_lines(std::string_view text) {
  std::vector<std::string_view> lines;
  std::size_t b = 0;
  while (b < text.size()) {
    std::size_t e = text.find('\n', b);
    if (e == std::string_view::npos) e = text.size();
    std::string_view line = text.substr(b, e - b);
    if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
    lines.push_back(line);
    b = e + 1;
  }
  return lines;
}

std::vector<std::string_view> split_fields(std::string_view line, char sep) {
  std::vector<std::string_view> out;
  std::size_t b = 0;
  while (true) {
    const std::size_t e = line.find(sep, b);
    if (e == std::string_view::npos) {
      out.push_back(line.substr(b));
      return out;
    }
    out.push_back(line.substr(b, e - b));
    b = e + 1;
  }
}

std::string_view trim(std::string_view s) {
  while (!s.empty() && (s.front() == ' ' || s.front() == '\t' || s.front() == '"')) s.remove_prefix(1);
  while (!s.empty() && (s.back() == ' ' || s.back() == '\t' || s.back() == '"')) s.remove_suffix(1);
  return s;
}

bool parse_double(std::string_view field, double* out) {
  field = trim(field);
  if (field.empty()) return false;
  if (field == "nan" || field == "NaN" || field == "NAN") {
    *out = std::nan("");
    return true;
  }
  if (field.front() == '+') field.remove_prefix(1);
  const auto [p, ec] = std::from_chars(field.data(), field.data() + field.size(), *out);
  return ec == std::errc() && p == field.data() + field.size() && !std::isinf(*out);
}

std::string_view header_row(std::string_view text) {
  std::size_t b = 0;
  while (b < text.size() && text[b] == '#') {
    const std::size_t nl = text.find('\n', b);
    if (nl == std::string_view::npos) return {};
    b = nl + 1;
  }
  return text.substr(b, text.find('\n', b) - b);
}

char guess_separator(std::string_view header) {
  std::size_t best = 0;
  char sep = ',';
  for (char c : {',', '\t', ';'}) {
    std::size_t n = 0;
    for (char h : header) n += (h == c);
    if (n > best) { best = n; sep = c; }
  }
  return sep;
}

}  // namespace mvalign::text
