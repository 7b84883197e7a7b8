#include "formats/text/toml.hpp"

#include <charconv>
#include <cmath>
#include <string>
#include <vector>

namespace mvalign::toml {
namespace {

using json::Value;
constexpr int kMaxDepth = 128;

bool is_bare_key_char(char c) {
  return (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '_' ||
         c == '-';
}

class Parser {
 public:
  explicit Parser(std::string_view text) : s_(text) {}

  Result<Value> document() {
    Value root = Value::make_object({});
    Value* current = &root;
    while (true) {
      skip_ws_comments_newlines();
      if (pos_ >= s_.size()) break;
      if (s_[pos_] == '[') {
        const bool array_of_tables = s_.substr(pos_, 2) == "[[";
        pos_ += array_of_tables ? 2 : 1;
        std::vector<std::string> path;
        MVALIGN_RETURN_IF_ERROR(key_path(&path));
        skip_ws();
        if (s_.substr(pos_, array_of_tables ? 2 : 1) != (array_of_tables ? "]]" : "]"))
          return error("expected ']' to close the table header");
        pos_ += array_of_tables ? 2 : 1;
        MVALIGN_RETURN_IF_ERROR(end_of_line());
        Result<Value*> table = open_table(&root, path, array_of_tables);
        if (!table) return table.status();
        current = *table;
        continue;
      }
      MVALIGN_RETURN_IF_ERROR(key_value(current, 0));
      MVALIGN_RETURN_IF_ERROR(end_of_line());
    }
    return root;
  }

 private:
  Status error(const std::string& what) const {
    int line = 1;
    for (std::size_t i = 0; i < pos_ && i < s_.size(); ++i)
      if (s_[i] == '\n') ++line;
    return parse_error("line " + std::to_string(line) + ": " + what);
  }
  bool at(char c) const { return pos_ < s_.size() && s_[pos_] == c; }
  void skip_ws() {
    while (pos_ < s_.size() && (s_[pos_] == ' ' || s_[pos_] == '\t')) ++pos_;
  }
  void skip_comment() {
    if (at('#'))
      while (pos_ < s_.size() && s_[pos_] != '\n') ++pos_;
  }
  void skip_ws_comments_newlines() {
    while (true) {
      skip_ws();
      skip_comment();
      if (at('\n')) { ++pos_; continue; }
      if (s_.substr(pos_, 2) == "\r\n") { pos_ += 2; continue; }
      break;
    }
  }
  Status end_of_line() {
    skip_ws();
    skip_comment();
    if (pos_ >= s_.size()) return Status::ok();
    if (at('\n')) { ++pos_; return Status::ok(); }
    if (s_.substr(pos_, 2) == "\r\n") { pos_ += 2; return Status::ok(); }
    return error("expected the end of the line");
  }

  Status simple_key(std::string* out) {
    skip_ws();
    if (at('"')) return basic_string(out);
    if (at('\'')) return literal_string(out);
    const std::size_t b = pos_;
    while (pos_ < s_.size() && is_bare_key_char(s_[pos_])) ++pos_;
    if (pos_ == b) return error("expected a key");
    out->assign(s_.substr(b, pos_ - b));
    return Status::ok();
  }
  Status key_path(std::vector<std::string>* path) {
    while (true) {
      std::string k;
      MVALIGN_RETURN_IF_ERROR(simple_key(&k));
      path->push_back(std::move(k));
      skip_ws();
      if (!at('.')) return Status::ok();
      ++pos_;
    }
  }

  // Walks/creates tables along `path` below `table`; the last element becomes the target.
  Result<Value*> open_table(Value* root, const std::vector<std::string>& path, bool array_of_tables) {
    Value* t = root;
    for (std::size_t i = 0; i < path.size(); ++i) {
      const bool last = i + 1 == path.size();
      Value* next = t->find_mutable(path[i]);
      if (!next) {
        Value fresh = (last && array_of_tables) ? Value::make_array({}) : Value::make_object({});
        t->mutable_members().emplace_back(path[i], std::move(fresh));
        next = &t->mutable_members().back().second;
      }
      if (next->is_array()) {
        if (last && array_of_tables) {
          next->mutable_array().push_back(Value::make_object({}));
          return &next->mutable_array().back();
        }
        if (last) return error("'" + path[i] + "' is an array of tables, not a table");
        if (next->array().empty() || !next->array().back().is_object())
          return error("'" + path[i] + "' is an array, not a table");
        next = &next->mutable_array().back();
      } else if (!next->is_object()) {
        return error("'" + path[i] + "' is already a value, not a table");
      } else if (last && array_of_tables) {
        return error("'" + path[i] + "' is a table, not an array of tables");
      }
      t = next;
    }
    return t;
  }

  Status key_value(Value* table, int depth) {
    std::vector<std::string> path;
    MVALIGN_RETURN_IF_ERROR(key_path(&path));
    skip_ws();
    if (!at('=')) return error("expected '=' after key '" + path.back() + "'");
    ++pos_;
    skip_ws();
    Value v = Value::make_null();
    MVALIGN_RETURN_IF_ERROR(value(&v, depth));
    Value* t = table;
    for (std::size_t i = 0; i + 1 < path.size(); ++i) {
      Value* next = t->find_mutable(path[i]);
      if (!next) {
        t->mutable_members().emplace_back(path[i], Value::make_object({}));
        next = &t->mutable_members().back().second;
      }
      if (!next->is_object()) return error("'" + path[i] + "' is not a table");
      t = next;
    }
    if (t->find(path.back())) return error("key '" + path.back() + "' is defined twice");
    t->mutable_members().emplace_back(path.back(), std::move(v));
    return Status::ok();
  }

  Status value(Value* out, int depth) {
    if (depth > kMaxDepth) return error("nesting deeper than 128 levels");
    if (pos_ >= s_.size()) return error("expected a value");
    const char c = s_[pos_];
    std::string str;
    if (c == '"') {
      MVALIGN_RETURN_IF_ERROR(basic_string(&str));
      *out = Value::make_string(std::move(str));
      return Status::ok();
    }
    if (c == '\'') {
      MVALIGN_RETURN_IF_ERROR(literal_string(&str));
      *out = Value::make_string(std::move(str));
      return Status::ok();
    }
    if (c == '[') return array(out, depth);
    if (c == '{') return inline_table(out, depth);
    if (s_.substr(pos_, 4) == "true") { pos_ += 4; *out = Value::make_bool(true); return Status::ok(); }
    if (s_.substr(pos_, 5) == "false") { pos_ += 5; *out = Value::make_bool(false); return Status::ok(); }
    return number(out);
  }

  Status number(Value* out) {
    const std::size_t b = pos_;
    while (pos_ < s_.size() && (is_bare_key_char(s_[pos_]) || s_[pos_] == '+' || s_[pos_] == '.' ||
                                s_[pos_] == ':'))
      ++pos_;
    std::string tok;
    for (char ch : s_.substr(b, pos_ - b))
      if (ch != '_') tok.push_back(ch);
    if (tok.empty()) return error("expected a value");
    if (tok.find(':') != std::string::npos ||
        (tok.size() >= 10 && tok[4] == '-' && tok[7] == '-'))
      return error("dates and times are not supported in this reader");
    std::string_view t = tok;
    const bool neg = !t.empty() && t[0] == '-';
    if (!t.empty() && (t[0] == '+' || t[0] == '-')) t.remove_prefix(1);
    if (t == "inf") { *out = Value::make_number(neg ? -HUGE_VAL : HUGE_VAL); return Status::ok(); }
    if (t == "nan") { *out = Value::make_number(std::nan("")); return Status::ok(); }
    int base = 10;
    if (t.size() > 2 && t[0] == '0' && (t[1] == 'x' || t[1] == 'o' || t[1] == 'b')) {
      base = t[1] == 'x' ? 16 : t[1] == 'o' ? 8 : 2;
      t.remove_prefix(2);
      long long iv = 0;
      const auto [p, ec] = std::from_chars(t.data(), t.data() + t.size(), iv, base);
      if (ec != std::errc() || p != t.data() + t.size()) return error("malformed integer '" + tok + "'");
      *out = Value::make_number(static_cast<double>(neg ? -iv : iv));
      return Status::ok();
    }
    double d = 0;
    const auto [p, ec] = std::from_chars(t.data(), t.data() + t.size(), d);
    if (ec != std::errc() || p != t.data() + t.size() || t.empty() || t[0] == '.' ||
        t.back() == '.')
      return error("malformed value '" + tok + "'");
    *out = Value::make_number(neg ? -d : d);
    return Status::ok();
  }

  Status array(Value* out, int depth) {
    ++pos_;
    std::vector<Value> items;
    while (true) {
      skip_ws_comments_newlines();
      if (pos_ >= s_.size()) return error("unterminated array");
      if (at(']')) { ++pos_; break; }
      Value v = Value::make_null();
      MVALIGN_RETURN_IF_ERROR(value(&v, depth + 1));
      items.push_back(std::move(v));
      skip_ws_comments_newlines();
      if (at(',')) { ++pos_; continue; }
      if (at(']')) { ++pos_; break; }
      return error("expected ',' or ']' in array");
    }
    *out = Value::make_array(std::move(items));
    return Status::ok();
  }

  Status inline_table(Value* out, int depth) {
    ++pos_;
    Value t = Value::make_object({});
    skip_ws();
    if (at('}')) { ++pos_; *out = std::move(t); return Status::ok(); }
    while (true) {
      MVALIGN_RETURN_IF_ERROR(key_value(&t, depth + 1));
      skip_ws();
      if (at(',')) { ++pos_; continue; }
      if (at('}')) { ++pos_; break; }
      return error("expected ',' or '}' in inline table");
    }
    *out = std::move(t);
    return Status::ok();
  }

  Status literal_string(std::string* out) {
    const bool multi = s_.substr(pos_, 3) == "'''";
    pos_ += multi ? 3 : 1;
    if (multi && at('\n')) ++pos_;
    const std::string_view close = multi ? "'''" : "'";
    const std::size_t end = s_.find(close, pos_);
    if (end == std::string_view::npos) return error("unterminated literal string");
    const std::string_view body = s_.substr(pos_, end - pos_);
    if (!multi && body.find('\n') != std::string_view::npos) return error("newline in string");
    out->assign(body);
    pos_ = end + close.size();
    return Status::ok();
  }

  Status basic_string(std::string* out) {
    const bool multi = s_.substr(pos_, 3) == "\"\"\"";
    pos_ += multi ? 3 : 1;
    if (multi && at('\n')) ++pos_;
    while (true) {
      if (pos_ >= s_.size()) return error("unterminated string");
      if (multi ? s_.substr(pos_, 3) == "\"\"\"" : at('"')) {
        pos_ += multi ? 3 : 1;
        return Status::ok();
      }
      const char c = s_[pos_++];
      if (c == '\n' && !multi) return error("newline in string");
      if (c != '\\') { out->push_back(c); continue; }
      if (pos_ >= s_.size()) return error("unterminated escape");
      const char e = s_[pos_++];
      if (json::append_simple_escape(e, out)) continue;
      switch (e) {
        case '\n':  // line-ending backslash in a multi-line string
          while (pos_ < s_.size() && (s_[pos_] == ' ' || s_[pos_] == '\t' || s_[pos_] == '\n')) ++pos_;
          break;
        case 'u':
        case 'U': {
          const std::size_t n = e == 'u' ? 4 : 8;
          if (pos_ + n > s_.size()) return error("truncated unicode escape");
          unsigned cp = 0;
          const auto [p, ec] = std::from_chars(s_.data() + pos_, s_.data() + pos_ + n, cp, 16);
          if (ec != std::errc() || p != s_.data() + pos_ + n || cp > 0x10FFFF)
            return error("bad unicode escape");
          pos_ += n;
          json::append_utf8(out, cp);
          break;
        }
        default: return error(std::string("bad escape '\\") + e + "'");
      }
    }
  }

  std::string_view s_;
  std::size_t pos_ = 0;
};

}  // namespace

Result<Value> parse(std::string_view text) { return Parser(text).document(); }

}  // namespace mvalign::toml
