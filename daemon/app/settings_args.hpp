// The command line of a program configured by one settings table (mvalign-capture,
// mvalign-syncbox): --config FILE, --set key=value, --print-config, --help, and its own
// shorthands (a flag that sets one key) and flags.
#pragma once

#include <cstdio>
#include <functional>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "core/settings.hpp"
#include "formats/settings_file.hpp"

namespace mvalign {

struct SettingsArgs {
  std::string config_path;
  std::vector<std::string> overrides;
  bool print = false;
};

// `extra(arg, &i)` takes a flag of the program's own (reading argv[i + 1...] as it needs) and
// says whether it did. Returns an exit code when the program should end now (help, a bad flag).
inline std::optional<int> parse_settings_args(int argc, char** argv, const char* program,
                                              const std::vector<std::pair<std::string, std::string>>& shorthands,
                                              const std::function<bool(const std::string&, int*)>& extra,
                                              void (*usage)(std::FILE*), SettingsArgs* out) {
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    bool taken = false;
    for (const auto& [flag, key] : shorthands)
      if (!taken && a == flag && i + 1 < argc) {
        out->overrides.push_back(key + "=" + argv[++i]);
        taken = true;
      }
    if (taken || (extra && extra(a, &i))) continue;
    if ((a == "--config" || a == "--set") && i + 1 < argc) {
      (a == "--config" ? out->config_path : out->overrides.emplace_back()) = argv[++i];
    } else if (a == "--print-config") {
      out->print = true;
    } else if (a == "--help" || a == "-h") {
      usage(stdout);
      return 0;
    } else {
      std::fprintf(stderr, "%s: unknown or incomplete argument '%s'\n", program, a.c_str());
      usage(stderr);
      return 2;
    }
  }
  return std::nullopt;
}

// The configuration: defaults, the file, the overrides, then the config's own check().
template <class Config>
Result<Config> read_settings(const SettingsArgs& args, SettingsTable (*settings_of)(Config*)) {
  Config c;
  MVALIGN_RETURN_IF_ERROR(apply_settings(settings_of(&c), args.config_path, args.overrides));
  MVALIGN_RETURN_IF_ERROR(c.check());
  return c;
}

// --print-config: the table with the file and overrides applied, as TOML. Returns the exit code.
template <class Config>
int print_settings(const char* program, const SettingsArgs& args, SettingsTable (*settings_of)(Config*)) {
  Config c;
  SettingsTable t = settings_of(&c);
  if (Status st = apply_settings(t, args.config_path, args.overrides); !st) {
    std::fprintf(stderr, "%s: %s\n", program, st.message().c_str());
    return 2;
  }
  std::fputs(t.describe(std::string(program) + " settings").c_str(), stdout);
  return 0;
}

}  // namespace mvalign
