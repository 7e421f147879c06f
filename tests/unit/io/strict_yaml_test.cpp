// Strict YAML (and JSON): what the parsers accept silently (duplicate keys keep one value, a second
// document is ignored, complex keys cannot be named, NUL bytes end the text) is refused with file
// and line.
#include "io/strict_yaml.hpp"

#include <gtest/gtest.h>

#include "common/errors.hpp"
#include "io/json_util.hpp"

namespace {

using crest::InvalidSpec;
using crest::io::ParseYaml;
using crest::io::Source;

std::string Refusal(const std::string& text) {
  try {
    ParseYaml(text, Source{"f.yaml"});
  } catch (const InvalidSpec& e) {
    return e.what();
  }
  return "accepted";
}

TEST(StrictYaml, ADuplicateKeyIsRefusedNamingBothLines) {
  EXPECT_EQ(Refusal("design:\n  crossover_hz: 100\n  crossover_hz: 5000\n"),
            "f.yaml:3: key design.crossover_hz appears twice (lines 2 and 3): which value is "
            "meant? remove one");
  EXPECT_EQ(Refusal("mode: lockstep\nname: x\nmode: realtime\n"),
            "f.yaml:3: key mode appears twice (lines 1 and 3): which value is meant? remove one");
  // In a flow map and inside a list of maps as well.
  EXPECT_NE(Refusal("reset: { p: 0.5, p: 0.2 }\n").find("key reset.p appears twice"),
            std::string::npos);
  EXPECT_NE(Refusal("r:\n  - { w: 1, w: 2 }\n").find("key r[0].w appears twice"),
            std::string::npos);
  // The same key in two different maps is no duplicate.
  EXPECT_EQ(Refusal("a: { x: 1 }\nb: { x: 2 }\n"), "accepted");
}

TEST(StrictYaml, ASecondDocumentIsRefused) {
  EXPECT_EQ(Refusal("mode: lockstep\n---\nmode: realtime\n"),
            "f.yaml:2: a second YAML document: a crest file holds one");
  EXPECT_EQ(Refusal("a: 1\n...\n# after the end\nb: 2\n"),
            "f.yaml:4: a second YAML document: a crest file holds one");
  EXPECT_EQ(Refusal("a: 1\n...\n"), "accepted");
  EXPECT_EQ(Refusal("a: |\n  ---\n  text\n"), "accepted");  // inside a block scalar
  EXPECT_EQ(Refusal("---\nmode: lockstep\n"), "accepted");  // one document, marked
}

TEST(StrictYaml, ComplexKeysAreRefused) {
  EXPECT_EQ(Refusal("? [a, b]\n: 1\n"),
            "f.yaml:1: a key of the document is a list: keys must be plain strings");
  EXPECT_EQ(Refusal("design:\n  ? { a: 1 }\n  : 2\n"),
            "f.yaml:2: a key of design is a mapping: keys must be plain strings");
}

TEST(StrictYaml, NulBytesAndDeepNestingAreRefused) {
  EXPECT_EQ(Refusal(std::string("a: 1\nb: 2\0c: 3\n", 15)),
            "f.yaml:2: a NUL byte: the file is not YAML text (UTF-16 without a byte-order mark?)");
  std::string deep = "a: ";
  for (int i = 0; i < 100; ++i) deep += "[";
  for (int i = 0; i < 100; ++i) deep += "]";
  EXPECT_NE(Refusal(deep + "\n").find("is nested deeper than 64 levels"), std::string::npos);
  EXPECT_EQ(Refusal(""), "f.yaml: the document must be a mapping of keys");
  // Inputs on which yaml-cpp 0.7's LoadAll never returns (the fuzz test found ",# A").
  EXPECT_EQ(Refusal(","), "f.yaml: the document must be a mapping of keys");
  EXPECT_EQ(Refusal(",# A"), "f.yaml: the document must be a mapping of keys");
  EXPECT_EQ(Refusal("- 1\n- 2\n"), "f.yaml: the document must be a mapping of keys");
}

}  // namespace

namespace {

std::string JsonRefusal(const std::string& text) {
  try {
    crest::io::ParseJson(text, "c.json");
  } catch (const crest::InvalidSpec& e) {
    return e.what();
  }
  return "accepted";
}

// Nesting is counted before anything parses the text (brackets inside strings are text), and a
// text nested deeper than kMaxJsonDepth is refused: 2000 levels crashed the scope (issue 35).
TEST(StrictJson, NestingDeeperThanAnyCrestFileIsRefusedBeforeItIsParsed) {
  using crest::io::JsonNestingDepth;
  EXPECT_EQ(JsonNestingDepth("1"), 0u);
  EXPECT_EQ(JsonNestingDepth(R"({"a": [1, [2, {"b": 3}]], "c": []})"), 4u);
  EXPECT_EQ(JsonNestingDepth(R"({"a": "[[[{{{", "b": "\"[["})"), 1u);
  EXPECT_EQ(JsonNestingDepth(std::string(2000, '[') + std::string(2000, ']'), 16), 17u);
  const std::string deep = std::string(65, '[') + std::string(65, ']');
  EXPECT_EQ(JsonRefusal(deep),
            "c.json: arrays and objects nested more than 64 deep: not a crest file");
  const std::string ok = std::string(64, '[') + std::string(64, ']');
  EXPECT_EQ(JsonRefusal(ok), "accepted");
  EXPECT_EQ(JsonRefusal("{\"a\": " + std::string(100000, '[')),
            "c.json: arrays and objects nested more than 64 deep: not a crest file");
}

TEST(StrictJson, ADuplicateKeyIsRefusedNamingItsPath) {
  EXPECT_EQ(JsonRefusal(R"({"gamma": 0.5, "gamma": 1})"),
            "c.json: key gamma appears twice in its object: which value is meant? remove one");
  EXPECT_EQ(JsonRefusal(R"({"a": {"b": [1, {"c": 1, "c": 2}]}})"),
            "c.json: key a.b[1].c appears twice in its object: which value is meant? remove one");
  EXPECT_EQ(JsonRefusal(R"({"a": {"c": 1}, "b": {"c": 2}, "l": [{"c": 1}, {"c": 2}]})"),
            "accepted");
  EXPECT_NE(JsonRefusal(R"({"a": )").find("c.json: not valid JSON"), std::string::npos);
}

}  // namespace
