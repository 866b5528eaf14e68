// sim/json_reader: JSON text with bounded nesting and line:column errors, the typed accessors'
// defaults, ranges, pointers and unknown keys, and --set overrides on a plain document.
#include <gtest/gtest.h>

#include <fstream>

#include "sim/io/json_reader.hpp"
#include "sim/io/scene.hpp"
#include "test_util.hpp"

using namespace sim;
using testutil::error_of;

TEST(JsonReader, SyntaxErrorsGiveFileLineAndColumn) {
  const std::string path = testing::TempDir() + "/bad_scene.json";
  std::ofstream(path) << "{\n  \"name\": \"x\",\n  \"bodies\": [ }\n";
  try {
    load_scene(path);
    FAIL() << "no error";
  } catch (const InputError& e) { EXPECT_NE(std::string(e.what()).find(path + ":3:"), std::string::npos) << e.what(); }
}

TEST(JsonReader, NestingDeeperThanTheBoundIsRefusedWithItsLine) {
  std::string deep = "{\"a\":\n" + std::string(70, '[') + std::string(70, ']') + "}";
  const std::string e = error_of([&] { parse_json_text(deep, "d.json", 64); });
  EXPECT_NE(e.find("d.json:2:"), std::string::npos) << e;
  EXPECT_NE(e.find("at most 64 levels of nesting"), std::string::npos) << e;
  EXPECT_NO_THROW(parse_json_text("[[[1]]]", "ok.json", 64));
  // Brackets inside strings are not nesting.
  EXPECT_NO_THROW(parse_json_text("{\"s\": \"" + std::string(100, '[') + "\"}", "s.json", 64));
}

TEST(JsonReader, ADuplicateKeyIsRefusedNamingItsPointer) {
  EXPECT_EQ(error_of([] { parse_json_text(R"({"a": 1, "b": {"c": [0, {"d": 1, "d": 2}]}})", "k.json"); }),
            "k.json: /b/c/1/d: duplicate key (each key once per object)");
  EXPECT_EQ(error_of([] { parse_json_text(R"({"x/y": 1, "x/y": 2})", "k.json"); }),
            "k.json: /x~1y: duplicate key (each key once per object)");
  // The same key in sibling objects, or in an object inside an array after others, is fine.
  EXPECT_NO_THROW(parse_json_text(R"({"a": {"k": 1}, "b": {"k": 2}, "l": [{"k": 1}, {"k": 2}], "k": 3})", "ok.json"));
}

TEST(JsonReader, AccessorsFillDefaultsCheckRangesAndNameThePointer) {
  const std::string file = "t.json";
  const json doc = json::parse(R"({"a": {"x": 2.5, "n": 3, "s": "b", "v": [1, 2, 3], "w/k": true}})");
  json out;
  JsonObject root(&doc, "", &out, &file);
  JsonObject a = root.child("a");
  EXPECT_EQ(a.number("x", 0, 0, 10, "m"), 2.5);
  EXPECT_EQ(a.number("missing", 7, 0, 10, "m"), 7);
  EXPECT_EQ(a.integer("n", 0, 0, 5), 3);
  EXPECT_EQ(a.string("s", "a", {"a", "b"}), "b");
  EXPECT_EQ(a.vec3("v", Vec3::Zero()), Vec3(1, 2, 3));
  EXPECT_TRUE(a.boolean("w/k", false));
  a.finish();
  root.finish();
  EXPECT_EQ(out["a"]["missing"], 7) << "the default is written into the normalized copy";
  const std::string e1 = error_of([&] { JsonObject(&doc, "", &out, &file).child("a").number("x", 0, 0, 1, "m"); });
  EXPECT_NE(e1.find("t.json: /a/x: expected a number in [0, 1] (m), found 2.5"), std::string::npos) << e1;
  const std::string e2 = error_of([&] { JsonObject(&doc, "", &out, &file).child("a").integer("s", 0, 0, 5); });
  EXPECT_NE(e2.find("/a/s: expected an integer"), std::string::npos) << e2;
  const std::string e3 = error_of([&] { JsonObject(&doc, "", &out, &file).child("a").string("s", "a", {"a", "c"}); });
  EXPECT_NE(e3.find("expected one of \"a\", \"c\", found \"b\""), std::string::npos) << e3;
  EXPECT_EQ(json_pointer_escape("w/k~"), "w~1k~0");
}

// An unknown key lists every key the object accepts, the optional ones read only when present
// (has()) too, and names the nearest when it is a likely typo.
TEST(JsonReader, UnknownKeysAreRefusedNamingEveryKnownOneAndTheNearest) {
  const std::string file = "t.json";
  const json doc = json::parse(R"({"known": 1, "colr": 2})");
  json out;
  JsonObject o(&doc, "", &out, &file);
  o.number("known", 0, 0, 10, "");
  EXPECT_FALSE(o.has("color"));  // optional, absent: still a key of this object
  const std::string e = error_of([&] { o.finish(); });
  EXPECT_NE(e.find("t.json: /colr: unknown key (did you mean \"color\"?); expected one of: color, known"),
            std::string::npos)
      << e;
  const json far = json::parse(R"({"known": 1, "zzzzzz": 2})");
  JsonObject f(&far, "", &out, &file);
  f.number("known", 0, 0, 10, "");
  const std::string e2 = error_of([&] { f.finish(); });
  EXPECT_NE(e2.find("/zzzzzz: unknown key; expected one of: known"), std::string::npos) << e2;
}

TEST(JsonReader, NullRemovesAKey) {
  json doc = json::parse(R"({"probe": {"path": {"keys": [1, 2], "interp": "linear"}}, "l": [1, 2]})");
  apply_override(doc, "/probe/path/keys=null");
  apply_override(doc, "/probe/path/csv=\"path.csv\"");
  EXPECT_EQ(doc["probe"]["path"], json::parse(R"({"csv": "path.csv", "interp": "linear"})"));
  apply_override(doc, "/probe/absent=null");  // nothing to remove
  EXPECT_FALSE(doc["probe"].contains("absent"));
  EXPECT_NE(error_of([&] { apply_override(doc, "/l/0=null"); }).find("not an array element"), std::string::npos);
  EXPECT_EQ(doc["l"].size(), 2u);
}

TEST(JsonReader, OverridesNeedAnExistingIndexAndCreateObjectKeys) {
  json doc = json::parse(R"({"list": [{"a": 1}], "obj": {}})");
  apply_override(doc, "/list/0/a=2");
  apply_override(doc, "obj.new=[1,2]");
  apply_override(doc, "/obj/word=hello");
  EXPECT_EQ(doc["list"][0]["a"], 2);
  EXPECT_EQ(doc["obj"]["new"], json::array({1, 2}));
  EXPECT_EQ(doc["obj"]["word"], "hello");
  const std::string e = error_of([&] { apply_override(doc, "/list/3/a=1"); });
  EXPECT_NE(e.find("/list has 1 elements, expected an index below that"), std::string::npos) << e;
  EXPECT_NE(error_of([&] { apply_override(doc, "nothing"); }).find("expected POINTER=VALUE"), std::string::npos);
}
