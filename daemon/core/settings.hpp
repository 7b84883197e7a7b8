// One table of settings bound to the option fields they set: each key (section.key), its type,
// unit and meaning, and its default (the field's value when the table is read). mvalignd and
// mvalign align read TOML files and `--set key=value` into it (formats/settings_file.hpp) and
// print it as TOML; the options' own check() validates the result.
#pragma once

#include <cstdint>
#include <string>
#include <string_view>
#include <variant>
#include <vector>

#include "core/status.hpp"

namespace mvalign {

// A value as read from a file or a command line.
struct SettingValue {
  enum class Kind { kBool, kNumber, kString, kArray };
  Kind kind = Kind::kNumber;
  bool boolean = false;
  double number = 0;
  std::string text;
  std::vector<SettingValue> items;
};

class SettingsTable {
 public:
  using Field = std::variant<double*, int*, std::uint32_t*, bool*, std::string*, std::vector<std::string>*, std::vector<double>*>;
  struct Setting {
    std::string name;  // section.key (sections may nest: offline.clean.gate_chi2)
    Field field;
    std::string help;
    std::string unit;  // e.g. "s", "px", "video frames"; empty: a count or a flag
  };

  void add(std::string name, Field field, std::string help, std::string unit = "");
  const Setting* find(std::string_view name) const;
  const std::vector<Setting>& settings() const { return settings_; }
  // Errors name `where` and the key: "FILE: alignment.lag_frames must be an integer".
  Status set(std::string_view name, const SettingValue& value, std::string_view where) const;
  // As TOML: each section once, every key with its meaning and unit in a comment above it.
  std::string describe(std::string_view title) const;

 private:
  std::vector<Setting> settings_;
};

// A TOML basic string: quotes, backslashes and control characters escaped.
std::string toml_quoted(std::string_view s);
// A value as TOML (strings quoted, lists in brackets).
std::string setting_as_toml(const SettingsTable::Field& field);

}  // namespace mvalign
