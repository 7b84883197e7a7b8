// JSON (RFC 8259, strict) through nlohmann::json's SAX parser, as a small tree of our own that
// the readers walk (OpenPose, Panoptic, MediaPipe, our records). Depth-limited, so that any byte
// string gives a value or a located error.
#pragma once

#include <map>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include "core/status.hpp"

namespace mvalign::json {

class Value {
 public:
  enum class Type { kNull, kBool, kNumber, kString, kArray, kObject };

  Type type() const { return type_; }
  bool is_null() const { return type_ == Type::kNull; }
  bool is_number() const { return type_ == Type::kNumber; }
  bool is_string() const { return type_ == Type::kString; }
  bool is_array() const { return type_ == Type::kArray; }
  bool is_object() const { return type_ == Type::kObject; }

  double number() const { return number_; }
  bool boolean() const { return bool_; }
  const std::string& string() const { return string_; }
  const std::vector<Value>& array() const { return array_; }
  // nullptr when this is not an object or has no such key.
  const Value* find(std::string_view key) const;
  const std::vector<std::pair<std::string, Value>>& members() const { return object_; }
  // For builders (the parsers assemble arrays and objects in place).
  std::vector<Value>& mutable_array() { return array_; }
  std::vector<std::pair<std::string, Value>>& mutable_members() { return object_; }
  Value* find_mutable(std::string_view key);

  static Value make_null() { return Value(Type::kNull); }
  static Value make_bool(bool b) { Value v(Type::kBool); v.bool_ = b; return v; }
  static Value make_number(double d) { Value v(Type::kNumber); v.number_ = d; return v; }
  static Value make_string(std::string s) { Value v(Type::kString); v.string_ = std::move(s); return v; }
  static Value make_array(std::vector<Value> a) { Value v(Type::kArray); v.array_ = std::move(a); return v; }
  static Value make_object(std::vector<std::pair<std::string, Value>> o) {
    Value v(Type::kObject); v.object_ = std::move(o); return v;
  }

 private:
  explicit Value(Type t) : type_(t) {}
  Type type_;
  bool bool_ = false;
  double number_ = 0;
  std::string string_;
  std::vector<Value> array_;
  std::vector<std::pair<std::string, Value>> object_;  // in file order
};

// Errors read "line L column C: what".
Result<Value> parse(std::string_view text);

// Parses the JSON text of `where` (a file) and takes out its top-level array `key`; errors name
// `where`, and say it is not `kind` when there is no such array.
Result<Value> parse_array_member(std::string_view text, const std::string& where, std::string_view key, std::string_view kind);

// Appends `s` as a quoted JSON string.
void append_quoted(std::string* out, std::string_view s);

}  // namespace mvalign::json
