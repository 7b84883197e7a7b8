#include "core/settings.hpp"

#include <cmath>
#include <cstdio>
#include <limits>
#include <map>
#include <type_traits>

namespace mvalign {
namespace {

std::string number(double v) {
  char b[32];
  std::snprintf(b, sizeof b, "%.10g", v);
  return b;
}

std::string section_of(const std::string& name) { return name.substr(0, name.rfind('.')); }
std::string key_of(const std::string& name) { return name.substr(name.rfind('.') + 1); }

Status assign(double* f, const SettingValue& v) {
  if (v.kind != SettingValue::Kind::kNumber) return invalid_argument("must be a number");
  *f = v.number;
  return Status::ok();
}

template <class Int>
Status assign_integer(Int* f, const SettingValue& v) {
  if (v.kind != SettingValue::Kind::kNumber || v.number != std::floor(v.number) || v.number < static_cast<double>(std::numeric_limits<Int>::lowest()) ||
      v.number > static_cast<double>(std::numeric_limits<Int>::max()))
    return invalid_argument(std::is_signed_v<Int> ? "must be an integer" : "must be a whole number >= 0");
  *f = static_cast<Int>(v.number);
  return Status::ok();
}

Status assign(int* f, const SettingValue& v) { return assign_integer(f, v); }
Status assign(std::uint32_t* f, const SettingValue& v) { return assign_integer(f, v); }

Status assign(bool* f, const SettingValue& v) {
  if (v.kind != SettingValue::Kind::kBool) return invalid_argument("must be true or false");
  *f = v.boolean;
  return Status::ok();
}

Status assign(std::string* f, const SettingValue& v) {
  if (v.kind != SettingValue::Kind::kString) return invalid_argument("must be a string");
  *f = v.text;
  return Status::ok();
}

Status assign(std::vector<std::string>* f, const SettingValue& v) {
  if (v.kind != SettingValue::Kind::kArray) return invalid_argument("must be an array of strings");
  std::vector<std::string> out;
  for (const SettingValue& e : v.items) {
    if (e.kind != SettingValue::Kind::kString) return invalid_argument("must be an array of strings");
    out.push_back(e.text);
  }
  *f = std::move(out);
  return Status::ok();
}

Status assign(std::vector<double>* f, const SettingValue& v) {
  if (v.kind != SettingValue::Kind::kArray) return invalid_argument("must be an array of numbers");
  std::vector<double> out;
  for (const SettingValue& e : v.items) {
    if (e.kind != SettingValue::Kind::kNumber) return invalid_argument("must be an array of numbers");
    out.push_back(e.number);
  }
  *f = std::move(out);
  return Status::ok();
}

}  // namespace

void SettingsTable::add(std::string name, Field field, std::string help, std::string unit) {
  settings_.push_back({std::move(name), field, std::move(help), std::move(unit)});
}

const SettingsTable::Setting* SettingsTable::find(std::string_view name) const {
  for (const Setting& s : settings_)
    if (s.name == name) return &s;
  return nullptr;
}

Status SettingsTable::set(std::string_view name, const SettingValue& value, std::string_view where) const {
  const Setting* s = find(name);
  if (!s) return invalid_argument(std::string(where) + ": unknown key '" + std::string(name) + "' (--print-config lists them)");
  const Status st = std::visit([&](auto* field) { return assign(field, value); }, s->field);
  if (!st) return invalid_argument(std::string(where) + ": " + s->name + " " + st.message());
  return Status::ok();
}

std::string toml_quoted(std::string_view s) {
  std::string out = "\"";
  for (char c : s) {
    if (c == '"' || c == '\\') {
      out += '\\';
      out += c;
    } else if (static_cast<unsigned char>(c) < 0x20 || c == 0x7f) {
      char buf[8];
      std::snprintf(buf, sizeof buf, "\\u%04x", static_cast<unsigned>(static_cast<unsigned char>(c)));
      out += buf;
    } else {
      out += c;
    }
  }
  return out + "\"";
}

std::string setting_as_toml(const SettingsTable::Field& field) {
  struct Show {
    std::string operator()(const double* v) const { return number(*v); }
    std::string operator()(const int* v) const { return std::to_string(*v); }
    std::string operator()(const std::uint32_t* v) const { return std::to_string(*v); }
    std::string operator()(const bool* v) const { return *v ? "true" : "false"; }
    std::string operator()(const std::string* v) const { return toml_quoted(*v); }
    std::string operator()(const std::vector<std::string>* v) const {
      std::string s = "[";
      for (std::size_t i = 0; i < v->size(); ++i) s += (i ? ", " : "") + toml_quoted((*v)[i]);
      return s + "]";
    }
    std::string operator()(const std::vector<double>* v) const {
      std::string s = "[";
      for (std::size_t i = 0; i < v->size(); ++i) s += (i ? ", " : "") + number((*v)[i]);
      return s + "]";
    }
  };
  return std::visit(Show{}, field);
}

std::string SettingsTable::describe(std::string_view title) const {
  // Sections in the order of their first key, each once (TOML allows a table header only once).
  std::vector<std::string> order;
  std::map<std::string, std::vector<const Setting*>> by_section;
  for (const Setting& s : settings_) {
    const std::string sec = section_of(s.name);
    if (!by_section.count(sec)) order.push_back(sec);
    by_section[sec].push_back(&s);
  }
  std::string out = "# " + std::string(title) + " (every key, with its current value)\n";
  for (const std::string& sec : order) {
    out += "\n[" + sec + "]\n";
    for (const Setting* s : by_section[sec])
      out += "# " + s->help + (s->unit.empty() ? "" : " [" + s->unit + "]") + "\n" + key_of(s->name) + " = " + setting_as_toml(s->field) + "\n";
  }
  return out;
}

}  // namespace mvalign
