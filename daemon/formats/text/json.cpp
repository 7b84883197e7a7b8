#include "formats/text/json.hpp"

#include <cstdio>
#include <optional>

#include <nlohmann/json.hpp>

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

namespace {

constexpr int kMaxDepth = 256;

// nlohmann::json's SAX events into our Value tree, depth-limited (a hostile file cannot exhaust
// the stack) with the failure located by line and column.
class Builder : public nlohmann::json_sax<nlohmann::json> {
 public:
  explicit Builder(std::string_view text) : text_(text) {}

  bool null() override { return add(Value::make_null()); }
  bool boolean(bool b) override { return add(Value::make_bool(b)); }
  bool number_integer(number_integer_t v) override { return add(Value::make_number(static_cast<double>(v))); }
  bool number_unsigned(number_unsigned_t v) override { return add(Value::make_number(static_cast<double>(v))); }
  bool number_float(number_float_t v, const string_t&) override { return add(Value::make_number(v)); }
  bool string(string_t& s) override { return add(Value::make_string(std::move(s))); }
  bool binary(binary_t&) override { return fail(0, "binary values are not JSON"); }
  bool start_object(std::size_t) override { return open(Value::make_object({})); }
  bool key(string_t& k) override {
    key_ = std::move(k);
    return true;
  }
  bool end_object() override { return close(); }
  bool start_array(std::size_t) override { return open(Value::make_array({})); }
  bool end_array() override { return close(); }
  bool parse_error(std::size_t position, const std::string& last_token, const nlohmann::detail::exception& e) override {
    std::string what = e.what();
    // "[json.exception.parse_error.101] parse error at line 3, column 5: syntax error ... - <what>"
    if (const std::size_t dash = what.rfind(" - "); dash != std::string::npos) what = what.substr(dash + 3);
    if (last_token.empty() && position > text_.size()) what = "unexpected end of input";
    return fail(position, what);
  }

  Result<Value> result() {
    if (!error_.empty()) return parse_error_status();
    if (!root_) return Status(ErrorCode::kParse, "line 1 column 1: no JSON value");
    return std::move(*root_);
  }

 private:
  Status parse_error_status() const { return ::mvalign::parse_error(error_); }

  bool fail(std::size_t position, const std::string& what) {
    if (error_.empty()) {
      // position: bytes read, the offending one included.
      const std::size_t at = std::min(position > 0 ? position - 1 : 0, text_.size());
      int line = 1, column = 1;
      for (std::size_t i = 0; i < at; ++i) {
        if (text_[i] == '\n') ++line, column = 1;
        else ++column;
      }
      error_ = "line " + std::to_string(line) + " column " + std::to_string(column) + ": " + what;
    }
    return false;
  }
  bool add(Value v) {
    if (stack_.empty()) {
      root_ = std::move(v);
      return true;
    }
    Value& top = *stack_.back();
    if (top.is_array()) top.mutable_array().push_back(std::move(v));
    else top.mutable_members().emplace_back(std::move(key_), std::move(v));
    return true;
  }
  bool open(Value v) {
    if (static_cast<int>(stack_.size()) >= kMaxDepth) return fail(0, "nested deeper than " + std::to_string(kMaxDepth) + " levels");
    if (stack_.empty()) {
      root_ = std::move(v);
      stack_.push_back(&*root_);
      return true;
    }
    Value& top = *stack_.back();
    if (top.is_array()) {
      top.mutable_array().push_back(std::move(v));
      stack_.push_back(&top.mutable_array().back());
    } else {
      top.mutable_members().emplace_back(std::move(key_), std::move(v));
      stack_.push_back(&top.mutable_members().back().second);
    }
    return true;
  }
  bool close() {
    stack_.pop_back();
    return true;
  }

  std::string_view text_;
  std::optional<Value> root_;
  std::vector<Value*> stack_;  // the open arrays and objects (children are not moved while open)
  std::string key_;
  std::string error_;
};

}  // namespace

Result<Value> parse(std::string_view text) {
  Builder b(text);
  nlohmann::json::sax_parse(text.begin(), text.end(), &b, nlohmann::json::input_format_t::json, /*strict=*/true, /*ignore_comments=*/false);
  return b.result();
}

Result<Value> parse_array_member(std::string_view text, const std::string& where, std::string_view key, std::string_view kind) {
  Result<Value> doc = parse(text);
  if (!doc) return doc.status().with_context(where);
  Value* member = doc->find_mutable(key);
  if (!member || !member->is_array())
    return ::mvalign::parse_error(where + ": no \"" + std::string(key) + "\" array: not " + std::string(kind));
  return std::move(*member);
}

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
