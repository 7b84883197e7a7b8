#include "formats/text/yaml_lite.hpp"

#include <string>
#include <vector>

#include "formats/text/delimited.hpp"

namespace mvalign::yaml {
namespace {

using json::Value;
constexpr int kMaxDepth = 64;

struct Line {
  int number;          // 1-based
  int indent;
  std::string_view text;  // without indentation and trailing comment/space
};

std::string_view strip_comment(std::string_view s) {
  bool in_single = false, in_double = false;
  for (std::size_t i = 0; i < s.size(); ++i) {
    const char c = s[i];
    if (c == '\'' && !in_double) in_single = !in_single;
    else if (c == '"' && !in_single) in_double = !in_double;
    else if (c == '#' && !in_single && !in_double && (i == 0 || s[i - 1] == ' ' || s[i - 1] == '\t')) return s.substr(0, i);
  }
  return s;
}

Value scalar(std::string_view s) {
  while (!s.empty() && (s.front() == ' ' || s.front() == '\t')) s.remove_prefix(1);
  while (!s.empty() && (s.back() == ' ' || s.back() == '\t')) s.remove_suffix(1);
  if (s.size() >= 2 && (s.front() == '"' || s.front() == '\'') && s.back() == s.front())
    return Value::make_string(std::string(s.substr(1, s.size() - 2)));
  double d = 0;
  if (text::parse_double(s, &d)) return Value::make_number(d);
  if (s == "true" || s == "True") return Value::make_bool(true);
  if (s == "false" || s == "False") return Value::make_bool(false);
  if (s == "~" || s == "null") return Value::make_null();
  return Value::make_string(std::string(s));
}

std::string_view drop_tag(std::string_view s) {
  s = text::trim(s);
  if (s.starts_with("!")) {
    const std::size_t sp = s.find(' ');
    s = sp == std::string_view::npos ? std::string_view() : text::trim(s.substr(sp + 1));
  }
  return s;
}

class Parser {
 public:
  explicit Parser(std::string_view text) {
    int n = 0;
    for (std::string_view raw : text::split_lines(text)) {
      ++n;
      std::size_t indent = 0;
      while (indent < raw.size() && raw[indent] == ' ') ++indent;
      std::string_view t = strip_comment(raw.substr(indent));
      while (!t.empty() && (t.back() == ' ' || t.back() == '\t' || t.back() == '\r')) t.remove_suffix(1);
      if (t.empty()) continue;
      if (indent == 0 && (t.starts_with("%") || t == "---")) continue;
      if (indent == 0 && t == "...") break;
      if (t.find('\t') != std::string_view::npos && t.front() == '\t') { tab_line_ = n; }
      lines_.push_back({n, static_cast<int>(indent), t});
    }
  }

  Result<Value> document() {
    if (tab_line_) return parse_error("line " + std::to_string(tab_line_) + ": tabs cannot indent YAML");
    if (lines_.empty()) return Value::make_object({});
    Value v = Value::make_null();
    MVALIGN_RETURN_IF_ERROR(block(lines_[0].indent, &v, 0));
    if (pos_ < lines_.size()) return error(lines_[pos_].number, "unexpected indentation");
    return v;
  }

 private:
  Status error(int line, const std::string& what) const {
    return parse_error("line " + std::to_string(line) + ": " + what);
  }

  // A block (mapping or sequence) whose lines sit at exactly `indent`.
  Status block(int indent, Value* out, int depth) {
    if (depth > kMaxDepth) return error(lines_[pos_].number, "nesting deeper than 64 levels");
    const bool sequence = lines_[pos_].text.starts_with("- ") || lines_[pos_].text == "-";
    *out = sequence ? Value::make_array({}) : Value::make_object({});
    while (pos_ < lines_.size() && lines_[pos_].indent >= indent) {
      const Line line = lines_[pos_];
      if (line.indent > indent) return error(line.number, "unexpected indentation");
      if (sequence) {
        if (!(line.text.starts_with("- ") || line.text == "-")) return error(line.number, "expected '- ' in a sequence");
        ++pos_;
        Value item = Value::make_null();
        MVALIGN_RETURN_IF_ERROR(value(line, line.text.substr(1), indent, &item, depth));
        out->mutable_array().push_back(std::move(item));
        continue;
      }
      const std::size_t colon = key_colon(line.text);
      if (colon == std::string_view::npos) return error(line.number, "expected 'key: value'");
      const std::string key(text::trim(line.text.substr(0, colon)));
      if (out->find(key)) return error(line.number, "key '" + key + "' is defined twice");
      ++pos_;
      Value v = Value::make_null();
      MVALIGN_RETURN_IF_ERROR(value(line, line.text.substr(colon + 1), indent, &v, depth));
      out->mutable_members().emplace_back(key, std::move(v));
    }
    return Status::ok();
  }

  // The ':' that ends a key (outside quotes, followed by space or end).
  static std::size_t key_colon(std::string_view t) {
    bool in_single = false, in_double = false;
    for (std::size_t i = 0; i < t.size(); ++i) {
      if (t[i] == '\'' && !in_double) in_single = !in_single;
      else if (t[i] == '"' && !in_single) in_double = !in_double;
      else if (t[i] == ':' && !in_single && !in_double && (i + 1 == t.size() || t[i + 1] == ' ')) return i;
    }
    return std::string_view::npos;
  }

  // The value after "key:" or "-": inline scalar/flow, or a nested block on the next lines.
  Status value(const Line& line, std::string_view rest, int indent, Value* out, int depth) {
    rest = drop_tag(rest);
    if (rest.empty()) {
      if (pos_ < lines_.size() && lines_[pos_].indent > indent) return block(lines_[pos_].indent, out, depth + 1);
      // A "- " sequence may sit at the same indentation as its key.
      if (pos_ < lines_.size() && lines_[pos_].indent == indent && lines_[pos_].text.starts_with("- ") &&
          !line.text.starts_with("-"))
        return block(indent, out, depth + 1);
      *out = Value::make_null();
      return Status::ok();
    }
    if (rest.front() == '[' || rest.front() == '{') {
      // Flow collections may continue over the following, more indented lines.
      std::string flow(rest);
      int balance = 0;
      auto count = [&](std::string_view s) {
        for (char c : s) balance += (c == '[' || c == '{') - (c == ']' || c == '}');
      };
      count(rest);
      while (balance > 0 && pos_ < lines_.size() && lines_[pos_].indent > indent) {
        flow += ' ';
        flow += lines_[pos_].text;
        count(lines_[pos_].text);
        ++pos_;
      }
      if (balance != 0) return error(line.number, "unbalanced brackets in a flow collection");
      std::size_t p = 0;
      MVALIGN_RETURN_IF_ERROR(flow_value(flow, &p, out, line.number, depth));
      skip_spaces(flow, &p);
      if (p != flow.size()) return error(line.number, "unexpected text after a flow collection");
      return Status::ok();
    }
    if (key_colon(rest) != std::string_view::npos && !rest.starts_with("\"") && !rest.starts_with("'")) {
      // "- key: value" opens a mapping inside a sequence item.
      return error(line.number, "mappings inside sequence items are not supported");
    }
    *out = scalar(rest);
    return Status::ok();
  }

  static void skip_spaces(std::string_view s, std::size_t* p) {
    while (*p < s.size() && (s[*p] == ' ' || s[*p] == '\t')) ++*p;
  }

  Status flow_value(std::string_view s, std::size_t* p, Value* out, int line, int depth) {
    if (depth > kMaxDepth) return error(line, "nesting deeper than 64 levels");
    skip_spaces(s, p);
    if (*p >= s.size()) return error(line, "expected a value");
    const char open = s[*p];
    if (open == '[' || open == '{') {
      const char close = open == '[' ? ']' : '}';
      ++*p;
      *out = open == '[' ? Value::make_array({}) : Value::make_object({});
      while (true) {
        skip_spaces(s, p);
        if (*p < s.size() && s[*p] == close) { ++*p; return Status::ok(); }
        if (open == '{') {
          const std::size_t b = *p;
          while (*p < s.size() && s[*p] != ':' && s[*p] != close) ++*p;
          if (*p >= s.size() || s[*p] != ':') return error(line, "expected 'key: value' in a flow mapping");
          const std::string key(text::trim(s.substr(b, *p - b)));
          ++*p;
          Value v = Value::make_null();
          MVALIGN_RETURN_IF_ERROR(flow_value(s, p, &v, line, depth + 1));
          out->mutable_members().emplace_back(key, std::move(v));
        } else {
          Value v = Value::make_null();
          MVALIGN_RETURN_IF_ERROR(flow_value(s, p, &v, line, depth + 1));
          out->mutable_array().push_back(std::move(v));
        }
        skip_spaces(s, p);
        if (*p < s.size() && s[*p] == ',') { ++*p; continue; }
        if (*p < s.size() && s[*p] == close) { ++*p; return Status::ok(); }
        return error(line, close == ']' ? "expected ',' or ']' in a flow sequence" : "expected ',' or '}' in a flow mapping");
      }
    }
    const std::size_t b = *p;
    while (*p < s.size() && s[*p] != ',' && s[*p] != ']' && s[*p] != '}') ++*p;
    *out = scalar(s.substr(b, *p - b));
    return Status::ok();
  }

  std::vector<Line> lines_;
  std::size_t pos_ = 0;
  int tab_line_ = 0;
};

}  // namespace

Result<Value> parse(std::string_view text) { return Parser(text).document(); }

}  // namespace mvalign::yaml
