// A SettingsTable (core/settings.hpp) read from TOML text and from `--set section.key=value`.
#pragma once

#include <string>
#include <string_view>
#include <vector>

#include "core/settings.hpp"

namespace mvalign {

// Every key of the TOML text (tables nest as dotted keys); errors name `where` and the key.
Status apply_settings_toml(const SettingsTable& table, std::string_view toml_text, const std::string& where);
// "section.key=value", the value as TOML; a bare word is a string, as a shell user writes it.
Status apply_setting_override(const SettingsTable& table, const std::string& key_equals_value);
// A TOML file (empty path: nothing), then the overrides in order.
Status apply_settings(const SettingsTable& table, const std::string& path, const std::vector<std::string>& overrides);

}  // namespace mvalign
