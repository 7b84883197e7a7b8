#include "formats/text/yaml_lite.hpp"

#include <yaml-cpp/yaml.h>

#include <charconv>
#include <string>
#include <vector>

namespace mvalign::yaml {
namespace {

using json::Value;

Status error_at(const YAML::Mark& mark, const std::string& what) {
  return parse_error("line " + std::to_string(mark.line + 1) + ": " + what);
}

Value scalar(const YAML::Node& n) {
  const std::string& s = n.Scalar();
  if (n.Tag() == "?" && !s.empty()) {  // plain (unquoted): a number if it reads as one
    double d = 0;
    const char* end = s.data() + s.size();
    const auto [p, ec] = std::from_chars(s.data() + (s[0] == '+' ? 1 : 0), end, d);
    if (ec == std::errc() && p == end) return Value::make_number(d);
  }
  return Value::make_string(s);
}

Result<Value> convert(const YAML::Node& n) {
  switch (n.Type()) {
    case YAML::NodeType::Map: {
      std::vector<std::pair<std::string, Value>> members;
      for (const auto& kv : n) {
        const std::string key = kv.first.Scalar();
        for (const auto& [k, v] : members)
          if (k == key) return error_at(kv.first.Mark(), "key '" + key + "' appears twice");
        Result<Value> v = convert(kv.second);
        if (!v) return v.status();
        members.emplace_back(key, std::move(*v));
      }
      return Value::make_object(std::move(members));
    }
    case YAML::NodeType::Sequence: {
      std::vector<Value> items;
      for (const auto& e : n) {
        Result<Value> v = convert(e);
        if (!v) return v.status();
        items.push_back(std::move(*v));
      }
      return Value::make_array(std::move(items));
    }
    case YAML::NodeType::Scalar: return scalar(n);
    default: return Value::make_null();
  }
}

}  // namespace

Result<Value> parse(std::string_view text) {
  // OpenCV writes "%YAML:1.0", which is no YAML directive: read the document without it.
  std::string doc(text);
  if (doc.starts_with("%YAML:")) doc.replace(0, doc.find('\n') == std::string::npos ? doc.size() : doc.find('\n'), "#");
  try {
    const YAML::Node root = YAML::Load(doc);
    if (!root.IsMap()) return parse_error("line 1: expected a mapping of keys at the top");
    return convert(root);
  } catch (const YAML::Exception& e) {
    return error_at(e.mark, e.msg);
  }
}

}  // namespace mvalign::yaml
