#include "formats/settings_file.hpp"

#include "formats/file_bytes.hpp"
#include "formats/text/toml.hpp"

namespace mvalign {
namespace {

SettingValue value_of(const json::Value& v) {
  SettingValue out;
  switch (v.type()) {
    case json::Value::Type::kBool: out.kind = SettingValue::Kind::kBool, out.boolean = v.boolean(); break;
    case json::Value::Type::kString: out.kind = SettingValue::Kind::kString, out.text = v.string(); break;
    case json::Value::Type::kArray:
      out.kind = SettingValue::Kind::kArray;
      for (const json::Value& e : v.array()) out.items.push_back(value_of(e));
      break;
    case json::Value::Type::kNumber: out.number = v.number(); break;
    default: out.kind = SettingValue::Kind::kString; break;  // TOML has no null; tables are walked, not assigned
  }
  return out;
}

Status apply_table(const SettingsTable& t, const json::Value& table, const std::string& prefix, const std::string& where) {
  for (const auto& [key, value] : table.members()) {
    const std::string name = prefix.empty() ? key : prefix + "." + key;
    MVALIGN_RETURN_IF_ERROR(value.is_object() ? apply_table(t, value, name, where) : t.set(name, value_of(value), where));
  }
  return Status::ok();
}

}  // namespace

Status apply_settings_toml(const SettingsTable& t, std::string_view text, const std::string& where) {
  Result<json::Value> doc = toml::parse(text);
  if (!doc) return Status(ErrorCode::kParse, where + ": " + doc.status().message());
  return apply_table(t, *doc, "", where);
}

Status apply_setting_override(const SettingsTable& t, const std::string& o) {
  const auto eq = o.find('=');
  if (eq == std::string::npos || eq == 0) return invalid_argument("--set " + o + ": expected section.key=value");
  const std::string name = o.substr(0, eq), value = o.substr(eq + 1);
  // A string setting takes the text as it is (--set capture.keep_all=false, a pipeline with '='),
  // unless it is quoted.
  if (const SettingsTable::Setting* s = t.find(name); s && std::holds_alternative<std::string*>(s->field) && !value.starts_with('"')) {
    SettingValue text;
    text.kind = SettingValue::Kind::kString;
    text.text = value;
    return t.set(name, text, "--set");
  }
  Result<json::Value> v = toml::parse("v = " + value);
  if (!v) v = toml::parse("v = " + toml_quoted(value));
  if (!v) return invalid_argument("--set " + o + ": " + v.status().message());
  return t.set(name, value_of(*v->find("v")), "--set");
}

Status apply_settings(const SettingsTable& t, const std::string& path, const std::vector<std::string>& overrides) {
  if (!path.empty()) {
    Result<std::string> bytes = read_file_bytes(path);
    if (!bytes) return bytes.status();
    MVALIGN_RETURN_IF_ERROR(apply_settings_toml(t, *bytes, path));
  }
  for (const std::string& o : overrides) MVALIGN_RETURN_IF_ERROR(apply_setting_override(t, o));
  return Status::ok();
}

}  // namespace mvalign
