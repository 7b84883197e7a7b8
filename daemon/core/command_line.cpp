#include "core/command_line.hpp"

#include <algorithm>
#include <cmath>
#include <cstdlib>

namespace mvalign {

const std::string* Args::get(const std::string& k) const {
  auto it = options.find(k);
  return it == options.end() || it->second.empty() ? nullptr : &it->second.back();
}

std::optional<double> Args::number(const std::string& name, double lo, double hi) {
  const std::string* v = get(name);
  if (!v) return std::nullopt;
  char* end = nullptr;
  const double x = std::strtod(v->c_str(), &end);
  if (v->empty() || !end || *end != '\0' || !std::isfinite(x) || x < lo || x > hi) {
    if (error.empty()) error = "--" + name + " " + *v + ": expected a number in [" + std::to_string(lo) + ", " + std::to_string(hi) + "]";
    return std::nullopt;
  }
  return x;
}

std::optional<long long> Args::integer(const std::string& name, long long lo, long long hi) {
  const std::string* v = get(name);
  if (!v) return std::nullopt;
  char* end = nullptr;
  const long long x = std::strtoll(v->c_str(), &end, 10);
  if (v->empty() || !end || *end != '\0' || x < lo || x > hi) {
    if (error.empty()) error = "--" + name + " " + *v + ": expected an integer in [" + std::to_string(lo) + ", " + std::to_string(hi) + "]";
    return std::nullopt;
  }
  return x;
}

Args parse_args(const std::vector<std::string>& argv, const std::vector<std::string>& with_value, const std::vector<std::string>& switches) {
  Args a;
  for (std::size_t i = 0; i < argv.size(); ++i) {
    const std::string& s = argv[i];
    if (s == "--help" || s == "-h") { a.flags.insert("help"); continue; }
    if (!s.starts_with("--")) { a.positional.push_back(s); continue; }
    const std::string k = s.substr(2);
    if (std::find(switches.begin(), switches.end(), k) != switches.end()) { a.flags.insert(k); continue; }
    if (std::find(with_value.begin(), with_value.end(), k) == with_value.end()) { a.error = "unknown option " + s; return a; }
    if (i + 1 >= argv.size()) { a.error = s + " needs a value"; return a; }
    a.options[k].push_back(argv[++i]);
  }
  return a;
}

bool parse_positive(const std::string& s, double* out) {
  char* end = nullptr;
  *out = std::strtod(s.c_str(), &end);
  return end && *end == '\0' && std::isfinite(*out) && *out > 0;
}

}  // namespace mvalign
