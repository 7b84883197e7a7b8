// TOML through toml++ (Debian's libtomlplusplus-dev, its compiled library), turned into our
// json::Value tree.
#include "formats/text/toml.hpp"

#include <toml++/toml.h>

#include <string>

namespace mvalign::toml {
namespace {

using json::Value;

Result<Value> convert(const ::toml::node& n);

Result<Value> convert_table(const ::toml::table& t) {
  std::vector<std::pair<std::string, Value>> members;
  for (const auto& [key, node] : t) {
    Result<Value> v = convert(node);
    if (!v) return v.status();
    members.emplace_back(std::string(key.str()), std::move(*v));
  }
  return Value::make_object(std::move(members));
}

Result<Value> convert(const ::toml::node& n) {
  if (const auto* t = n.as_table()) return convert_table(*t);
  if (const auto* a = n.as_array()) {
    std::vector<Value> items;
    for (const ::toml::node& e : *a) {
      Result<Value> v = convert(e);
      if (!v) return v.status();
      items.push_back(std::move(*v));
    }
    return Value::make_array(std::move(items));
  }
  if (const auto* s = n.as_string()) return Value::make_string(s->get());
  if (const auto* i = n.as_integer()) return Value::make_number(static_cast<double>(i->get()));
  if (const auto* f = n.as_floating_point()) return Value::make_number(f->get());
  if (const auto* b = n.as_boolean()) return Value::make_bool(b->get());
  // Dates and times: none of our files has one, and a number would be a guess.
  return parse_error("line " + std::to_string(n.source().begin.line) + ": dates and times are not used in these files");
}

}  // namespace

Result<Value> parse(std::string_view text) {
  try {
    const ::toml::table doc = ::toml::parse(text);
    return convert_table(doc);
  } catch (const ::toml::parse_error& e) {
    return parse_error("line " + std::to_string(e.source().begin.line) + ": " + std::string(e.description()));
  }
}

}  // namespace mvalign::toml
