#include "formats/text/json.hpp"

#include <charconv>
#include <cmath>
#include <cstdio>

namespace mvalign::json {

const Value* Value::find(std::string_view key) const {
  if (type_ != Type::kObject) return nullptr;
  for (const auto& [k, v] : object_)
    if (k == key) return &v;
  return nullptr;
}

Value* Value::find_mutable(std::string_view key) {
  if (type_ != Type::kObject) return nullptr;
  for (auto& [k, v] : object_)
    if (k == key) return &v;
  return nullptr;
}

void append_utf8(std::string* out, unsigned cp) {
  if (cp < 0x80) {
    out->push_back(static_cast<char>(cp));
  } else if (cp < 0x800) {
    out->push_back(static_cast<char>(0xC0 | (cp >> 6)));
    out->push_back(static_cast<char>(0x80 | (cp & 0x3F)));
  } else if (cp < 0x10000) {
    out->push_back(static_cast<char>(0xE0 | (cp >> 12)));
    out->push_back(static_cast<char>(0x80 | ((cp >> 6) & 0x3F)));
    out->push_back(static_cast<char>(0x80 | (cp & 0x3F)));
  } else {
    out->push_back(static_cast<char>(0xF0 | (cp >> 18)));
    out->push_back(static_cast<char>(0x80 | ((cp >> 12) & 0x3F)));
    out->push_back(static_cast<char>(0x80 | ((cp >> 6) & 0x3F)));
    out->push_back(static_cast<char>(0x80 | (cp & 0x3F)));
  }
}

bool append_simple_escape(char e, std::string* out) {
  constexpr std::string_view kFrom = "\"\\bfnrt", kTo = "\"\\\b\f\n\r\t";
  const std::size_t i = kFrom.find(e);
  if (i == std::string_view::npos) return false;
  out->push_back(kTo[i]);
  return true;
}

namespace {

constexpr int kMaxDepth = 256;

class Parser {
 public:
  explicit Parser(std::string_view text) : s_(text) {}

  Result<Value> document() {
    skip_ws();
    Value v = Value::make_null();
    if (Status st = value(&v, 0); !st) return st;
    skip_ws();
    if (pos_ != s_.size()) return error("unexpected text after the JSON value");
    return v;
  }

 private:
  Status error(const std::string& what) const {
    int line = 1, col = 1;
    for (std::size_t i = 0; i < pos_ && i < s_.size(); ++i) {
      if (s_[i] == '\n') { ++line; col = 1; } else { ++col; }
    }
    return parse_error("line " + std::to_string(line) + " column " + std::to_string(col) + ": " +
                       what);
  }
  void skip_ws() {
    while (pos_ < s_.size() &&
           (s_[pos_] == ' ' || s_[pos_] == '\t' || s_[pos_] == '\n' || s_[pos_] == '\r'))
      ++pos_;
  }
  bool literal(std::string_view word) {
    if (s_.substr(pos_, word.size()) != word) return false;
    pos_ += word.size();
    return true;
  }

  Status value(Value* out, int depth) {
    if (depth > kMaxDepth) return error("nesting deeper than 256 levels");
    if (pos_ >= s_.size()) return error("unexpected end of input, expected a value");
    const char c = s_[pos_];
    if (c == '{') return object(out, depth);
    if (c == '[') return array(out, depth);
    if (c == '"') {
      std::string str;
      MVALIGN_RETURN_IF_ERROR(string(&str));
      *out = Value::make_string(std::move(str));
      return Status::ok();
    }
    if (literal("true")) { *out = Value::make_bool(true); return Status::ok(); }
    if (literal("false")) { *out = Value::make_bool(false); return Status::ok(); }
    if (literal("null")) { *out = Value::make_null(); return Status::ok(); }
    // Non-standard but written by Python's json module for non-finite floats.
    if (literal("NaN")) { *out = Value::make_number(std::nan("")); return Status::ok(); }
    if (c == '-' || (c >= '0' && c <= '9')) return number(out);
    return error(std::string("unexpected character '") + c + "'");
  }

  Status number(Value* out) {
    const std::size_t start = pos_;
    if (s_[pos_] == '-') ++pos_;
    if (literal("Infinity")) {
      *out = Value::make_number(s_[start] == '-' ? -HUGE_VAL : HUGE_VAL);
      return Status::ok();
    }
    auto digits = [&] {
      const std::size_t b = pos_;
      while (pos_ < s_.size() && s_[pos_] >= '0' && s_[pos_] <= '9') ++pos_;
      return pos_ > b;
    };
    if (!digits()) return error("malformed number");
    if (pos_ < s_.size() && s_[pos_] == '.') {
      ++pos_;
      if (!digits()) return error("malformed number: no digits after '.'");
    }
    if (pos_ < s_.size() && (s_[pos_] == 'e' || s_[pos_] == 'E')) {
      ++pos_;
      if (pos_ < s_.size() && (s_[pos_] == '+' || s_[pos_] == '-')) ++pos_;
      if (!digits()) return error("malformed number: no digits in exponent");
    }
    double d = 0;
    const auto [ptr, ec] = std::from_chars(s_.data() + start, s_.data() + pos_, d);
    if (ec == std::errc::result_out_of_range) {
      d = (s_[start] == '-') ? -HUGE_VAL : HUGE_VAL;
    } else if (ec != std::errc() || ptr != s_.data() + pos_) {
      return error("malformed number");
    }
    *out = Value::make_number(d);
    return Status::ok();
  }

  Status hex4(unsigned* cp) {
    if (pos_ + 4 > s_.size()) return error("truncated \\u escape");
    unsigned v = 0;
    for (int i = 0; i < 4; ++i) {
      const char h = s_[pos_++];
      v <<= 4;
      if (h >= '0' && h <= '9') v |= static_cast<unsigned>(h - '0');
      else if (h >= 'a' && h <= 'f') v |= static_cast<unsigned>(h - 'a' + 10);
      else if (h >= 'A' && h <= 'F') v |= static_cast<unsigned>(h - 'A' + 10);
      else return error("bad hex digit in \\u escape");
    }
    *cp = v;
    return Status::ok();
  }

  Status string(std::string* out) {
    ++pos_;  // opening quote
    while (true) {
      if (pos_ >= s_.size()) return error("unterminated string");
      const char c = s_[pos_++];
      if (c == '"') return Status::ok();
      if (static_cast<unsigned char>(c) < 0x20) return error("control character in string");
      if (c != '\\') { out->push_back(c); continue; }
      if (pos_ >= s_.size()) return error("unterminated escape");
      const char e = s_[pos_++];
      if (append_simple_escape(e, out)) continue;
      switch (e) {
        case '/': out->push_back('/'); break;
        case 'u': {
          unsigned cp = 0;
          MVALIGN_RETURN_IF_ERROR(hex4(&cp));
          if (cp >= 0xD800 && cp < 0xDC00 && s_.substr(pos_, 2) == "\\u") {
            pos_ += 2;
            unsigned lo = 0;
            MVALIGN_RETURN_IF_ERROR(hex4(&lo));
            if (lo < 0xDC00 || lo > 0xDFFF) return error("bad UTF-16 surrogate pair");
            cp = 0x10000 + ((cp - 0xD800) << 10) + (lo - 0xDC00);
          }
          append_utf8(out, cp);
          break;
        }
        default: return error(std::string("bad escape '\\") + e + "'");
      }
    }
  }

  Status array(Value* out, int depth) {
    ++pos_;
    std::vector<Value> items;
    skip_ws();
    if (pos_ < s_.size() && s_[pos_] == ']') { ++pos_; *out = Value::make_array({}); return Status::ok(); }
    while (true) {
      skip_ws();
      Value v = Value::make_null();
      MVALIGN_RETURN_IF_ERROR(value(&v, depth + 1));
      items.push_back(std::move(v));
      skip_ws();
      if (pos_ >= s_.size()) return error("unterminated array");
      if (s_[pos_] == ',') { ++pos_; continue; }
      if (s_[pos_] == ']') { ++pos_; break; }
      return error("expected ',' or ']' in array");
    }
    *out = Value::make_array(std::move(items));
    return Status::ok();
  }

  Status object(Value* out, int depth) {
    ++pos_;
    std::vector<std::pair<std::string, Value>> members;
    skip_ws();
    if (pos_ < s_.size() && s_[pos_] == '}') { ++pos_; *out = Value::make_object({}); return Status::ok(); }
    while (true) {
      skip_ws();
      if (pos_ >= s_.size() || s_[pos_] != '"') return error("expected a quoted key in object");
      std::string key;
      MVALIGN_RETURN_IF_ERROR(string(&key));
      skip_ws();
      if (pos_ >= s_.size() || s_[pos_] != ':') return error("expected ':' after key \"" + key + "\"");
      ++pos_;
      skip_ws();
      Value v = Value::make_null();
      MVALIGN_RETURN_IF_ERROR(value(&v, depth + 1));
      members.emplace_back(std::move(key), std::move(v));
      skip_ws();
      if (pos_ >= s_.size()) return error("unterminated object");
      if (s_[pos_] == ',') { ++pos_; continue; }
      if (s_[pos_] == '}') { ++pos_; break; }
      return error("expected ',' or '}' in object");
    }
    *out = Value::make_object(std::move(members));
    return Status::ok();
  }

  std::string_view s_;
  std::size_t pos_ = 0;
};

}  // namespace

Result<Value> parse(std::string_view text) { return Parser(text).document(); }

void append_quoted(std::string* out, std::string_view s) {
  out->push_back('"');
  for (char c : s) {
    switch (c) {
      case '"': *out += "\\\""; break;
      case '\\': *out += "\\\\"; break;
      case '\n': *out += "\\n"; break;
      case '\r': *out += "\\r"; break;
      case '\t': *out += "\\t"; break;
      default:
        if (static_cast<unsigned char>(c) < 0x20) {
          char buf[8];
          std::snprintf(buf, sizeof buf, "\\u%04x", static_cast<unsigned>(c));
          *out += buf;
        } else {
          out->push_back(c);
        }
    }
  }
  out->push_back('"');
}

}  // namespace mvalign::json
