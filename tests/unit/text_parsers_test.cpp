#include <gtest/gtest.h>

#include "formats/text/json.hpp"
#include "formats/text/toml.hpp"
#include "formats/text/yaml_lite.hpp"

namespace mvalign {
namespace {

TEST(Json, ParsesNestedValuesAndEscapes) {
  Result<json::Value> v = json::parse(R"({"a": [1, -2.5e3, true, null], "s": "x\"\u00e9\ud83d\ude00", "o": {}})");
  ASSERT_TRUE(v) << v.status().message();
  ASSERT_TRUE(v->find("a")->is_array());
  EXPECT_EQ(v->find("a")->array()[1].number(), -2500);
  EXPECT_TRUE(v->find("a")->array()[2].boolean());
  EXPECT_TRUE(v->find("a")->array()[3].is_null());
  EXPECT_EQ(v->find("s")->string(), "x\"\xc3\xa9\xf0\x9f\x98\x80");
  EXPECT_TRUE(v->find("o")->is_object());
  EXPECT_EQ(v->find("missing"), nullptr);
}

TEST(Json, ErrorsCarryLineAndColumn) {
  Result<json::Value> v = json::parse("{\n  \"a\": [1,\n  2,,]\n}");
  ASSERT_FALSE(v);
  EXPECT_EQ(v.status().message().rfind("line 3 column 5", 0), 0u) << v.status().message();
  for (const char* bad : {"", "[", "{\"a\"}", "\"abc", "01x", "[1] 2", "{\"a\":tru}", "\"\\q\"", "-"})
    EXPECT_FALSE(json::parse(bad)) << bad;
  EXPECT_FALSE(json::parse(std::string(100000, '['))) << "depth is limited, no stack overflow";
}

TEST(Json, QuotingRoundTrips) {
  std::string s;
  json::append_quoted(&s, "a\"b\\c\n\x01");
  Result<json::Value> v = json::parse(s);
  ASSERT_TRUE(v);
  EXPECT_EQ(v->string(), "a\"b\\c\n\x01");
}

TEST(Toml, ParsesCalibrationStyleTables) {
  const char* text = R"(# Pose2Sim calibration
[cam_01]
name = "cam01"
size = [ 1088.0, 1920.0,]
matrix = [ [ 1681.2, 0.0, 533.0,], [ 0.0, 1681.0, 948.0,], [ 0.0, 0.0, 1.0,],]
distortions = [ -0.04, 0.13, 0.0006, 0.0007,]
rotation = [ 1.2, -0.5, 0.3,]
translation = [ 0.1, 1.2, 3.4,]
fisheye = false

[metadata]
adjusted = false
error = 0.0
a.b = 'literal'
hex = 0x1F
big = 1_000
multi = """
two lines"""
)";
  Result<json::Value> v = toml::parse(text);
  ASSERT_TRUE(v) << v.status().message();
  const json::Value* cam = v->find("cam_01");
  ASSERT_NE(cam, nullptr);
  EXPECT_EQ(cam->find("name")->string(), "cam01");
  EXPECT_EQ(cam->find("matrix")->array()[1].array()[1].number(), 1681.0);
  EXPECT_FALSE(cam->find("fisheye")->boolean());
  const json::Value* meta = v->find("metadata");
  EXPECT_EQ(meta->find("a")->find("b")->string(), "literal");
  EXPECT_EQ(meta->find("hex")->number(), 31);
  EXPECT_EQ(meta->find("big")->number(), 1000);
  EXPECT_EQ(meta->find("multi")->string(), "two lines");
}

TEST(Toml, ArraysOfTablesAndDottedHeaders) {
  Result<json::Value> v = toml::parse("[[cam]]\nx = 1\n[[cam]]\nx = 2\n[a.b.c]\nd = {e = 3, f = [1, 2]}\n");
  ASSERT_TRUE(v) << v.status().message();
  ASSERT_EQ(v->find("cam")->array().size(), 2u);
  EXPECT_EQ(v->find("cam")->array()[1].find("x")->number(), 2);
  EXPECT_EQ(v->find("a")->find("b")->find("c")->find("d")->find("e")->number(), 3);
}

TEST(Toml, ErrorsNameTheLine) {
  Result<json::Value> v = toml::parse("a = 1\nb = [1, 2\nc = 3\n");
  ASSERT_FALSE(v);
  EXPECT_EQ(v.status().message().rfind("line 3", 0), 0u) << v.status().message();
  Result<json::Value> dup = toml::parse("a = 1\na = 2\n");
  ASSERT_FALSE(dup);
  EXPECT_EQ(dup.status().message().rfind("line 2", 0), 0u) << dup.status().message();
  EXPECT_NE(dup.status().message().find("redefine"), std::string::npos) << "a key given twice";
  Result<json::Value> date = toml::parse("when = 1979-05-27T07:32:00Z\n");
  ASSERT_FALSE(date);
  EXPECT_NE(date.status().message().find("dates"), std::string::npos);
  for (const char* bad : {"=1", "a = ", "[a", "a = \"x", "a = 1 2", "a = [1,,2]", "[[a]]\n[a]\n"})
    EXPECT_FALSE(toml::parse(bad)) << bad;
}

TEST(Yaml, BlockAndFlowCollections) {
  Result<json::Value> v = yaml::parse("%YAML:1.0\n---\na: 1\nb:\n  c: [1, [2, 3], {d: x}]\n  e: 'quoted # not a comment'\nlist:\n- 4\n- five\n# done\n");
  ASSERT_TRUE(v) << v.status().message();
  EXPECT_EQ(v->find("a")->number(), 1);
  const json::Value* c = v->find("b")->find("c");
  ASSERT_TRUE(c && c->is_array());
  EXPECT_EQ(c->array()[1].array()[1].number(), 3);
  EXPECT_EQ(c->array()[2].find("d")->string(), "x");
  EXPECT_EQ(v->find("b")->find("e")->string(), "quoted # not a comment");
  EXPECT_EQ(v->find("list")->array()[1].string(), "five");
}

TEST(Yaml, ErrorsNameTheLine) {
  Result<json::Value> v = yaml::parse("a: 1\nb: [1, 2\nc: 3\n");
  ASSERT_FALSE(v);
  EXPECT_EQ(v.status().message().rfind("line 3", 0), 0u) << "where the unclosed list is found: " << v.status().message();
  Result<json::Value> dup = yaml::parse("a: 1\na: 2\n");
  ASSERT_FALSE(dup);
  EXPECT_EQ(dup.status().message(), "line 2: key 'a' appears twice");
  EXPECT_FALSE(yaml::parse("a: 1\n   b: 2\n"));
  EXPECT_FALSE(yaml::parse(std::string(10000, '[')));
}

}  // namespace
}  // namespace mvalign
