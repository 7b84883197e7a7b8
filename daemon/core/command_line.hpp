// Command-line options of our programs: `--name value` pairs (repeatable ones kept in order),
// `--flag` switches without a value, and bare arguments. Unknown options are errors; `--help` and
// `-h` are always the switch "help" (every command prints its usage and exits 0 on it).
#pragma once

#include <map>
#include <optional>
#include <set>
#include <string>
#include <vector>

namespace mvalign {

struct Args {
  std::map<std::string, std::vector<std::string>> options;
  std::set<std::string> flags;
  std::vector<std::string> positional;
  std::string error;  // empty when the command line parsed

  const std::string* get(const std::string& name) const;  // the last value given, or nullptr
  bool has(const std::string& flag) const { return flags.count(flag) > 0; }
  // Numeric values; on a malformed one, sets `error` (naming the option) and returns nullopt.
  std::optional<double> number(const std::string& name, double lo, double hi);
  std::optional<long long> integer(const std::string& name, long long lo, long long hi);
};

Args parse_args(const std::vector<std::string>& argv, const std::vector<std::string>& with_value,
                const std::vector<std::string>& switches = {});

bool parse_positive(const std::string& s, double* out);

}  // namespace mvalign
