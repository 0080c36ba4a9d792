#include "fge/core/json.h"
#include "support/error_of.h"

#include <gtest/gtest.h>

#include <cstdio>
#include <fstream>

namespace fge {
namespace {

using fge::test_support::error_of;

TEST(JsonReader, ReadsTypedKeysAndKeepsDefaultsForAbsentOnes) {
  const json::Json j = json::parse(R"({"n": 8, "x": 2.5, "on": true, "name": "fft", "whole": 8.0})", "cfg");
  int n = 0, whole = 0, absent = 7;
  double x = 0;
  bool on = false;
  std::string name;
  json::ObjectReader r(j, "cfg");
  r.read("n", n).read("x", x).read("on", on).read("name", name).read("whole", whole).read("absent", absent);
  r.finish();
  EXPECT_EQ(n, 8);
  EXPECT_EQ(x, 2.5);
  EXPECT_TRUE(on);
  EXPECT_EQ(name, "fft");
  EXPECT_EQ(whole, 8);
  EXPECT_EQ(absent, 7);
}

TEST(JsonReader, FractionalCountIsAnErrorNamingFileAndKey) {
  const json::Json j = json::parse(R"({"graspability": {"orientations": 8.7}})", "cfg.json");
  json::ObjectReader top(j, "cfg.json");
  json::ObjectReader r(top.at("graspability"), top.source(), top.path("graspability"));
  int n = 8;
  EXPECT_EQ(error_of([&] { r.read("orientations", n); }), "cfg.json: graspability.orientations: must be a whole number");
  EXPECT_EQ(n, 8);
}

TEST(JsonReader, UnknownKeyIsAnErrorListingTheKnownOnes) {
  const json::Json j = json::parse(R"({"sigma": 2, "sigmaa": 3, "comment": "ignored"})", "g.json");
  json::ObjectReader r(j, "g.json");
  double sigma = 0;
  r.read("sigma", sigma);
  EXPECT_EQ(error_of([&] { r.finish(); }), "g.json: sigmaa: unknown key (known: sigma)");
}

TEST(JsonReader, WrongTypesAndRangesAreErrors) {
  const json::Json j = json::parse(R"({"s": 3, "b": 1, "i": 3000000000, "u": -1, "d": "x", "f": 1e300})", "c");
  json::ObjectReader r(j, "c");
  std::string s;
  bool b = false;
  int i = 0;
  std::uint64_t u = 0;
  double d = 0;
  float f = 0;
  EXPECT_NE(error_of([&] { r.read("s", s); }).find("must be a string"), std::string::npos);
  EXPECT_NE(error_of([&] { r.read("b", b); }).find("true or false"), std::string::npos);
  EXPECT_NE(error_of([&] { r.read("i", i); }).find("out of range"), std::string::npos);
  EXPECT_NE(error_of([&] { r.read("u", u); }).find("non-negative"), std::string::npos);
  EXPECT_NE(error_of([&] { r.read("d", d); }).find("must be a number"), std::string::npos);
  EXPECT_NE(error_of([&] { r.read("f", f); }).find("out of range"), std::string::npos);
}

TEST(JsonReader, RequiredAndChoice) {
  enum class Mode { a, b };
  const json::Json j = json::parse(R"({"mode": "b", "bad": "c"})", "c");
  json::ObjectReader r(j, "c");
  Mode m = Mode::a;
  r.choice("mode", m, {{"a", Mode::a}, {"b", Mode::b}});
  EXPECT_EQ(m, Mode::b);
  EXPECT_EQ(error_of([&] { r.choice("bad", m, {{"a", Mode::a}, {"b", Mode::b}}); }), "c: bad: must be one of: a, b");
  int k = 0;
  EXPECT_EQ(error_of([&] { r.require("k", k); }), "c: missing key \"k\"");
}

TEST(JsonReader, ChoiceTablesReadAndWriteTheSameNames) {
  enum class Mode { fast, exact };
  constexpr std::pair<std::string_view, Mode> kModes[] = {{"fast", Mode::fast}, {"exact", Mode::exact}};
  const json::Json j = json::parse(R"({"mode": "exact", "other": 3})", "c");
  json::ObjectReader r(j, "c");
  Mode m = Mode::fast;
  r.choice("mode", m, kModes);
  EXPECT_EQ(m, Mode::exact);
  EXPECT_EQ(json::choice_name(m, kModes), "exact");
  EXPECT_EQ(error_of([&] { r.choice("other", m, kModes); }), "c: other: must be one of: fast, exact");
}

TEST(JsonWriter, WritesWholeFilesOrNamesThePath) {
  const std::string path = testing::TempDir() + "fge_json_test_out.json";
  json::write_file(path, json::Json{{"a", 1}});
  EXPECT_EQ(json::read_file(path), (json::Json{{"a", 1}}));
  EXPECT_EQ(error_of([] { json::write_file("/nonexistent/dir/x.json", json::Json::object()); }),
            "/nonexistent/dir/x.json: cannot create file");
  EXPECT_EQ(error_of([] { json::write_file("/dev/full", json::Json::object()); }), "/dev/full: cannot write file");
  std::remove(path.c_str());
}

TEST(JsonWriter, BytesThatAreNotUtf8BecomeReplacementCharacters) {
  // A recorded file name need not be UTF-8; nlohmann's own dump() throws on it.
  const json::Json j = {{"input", std::string("scan_\xff.png")}};
  EXPECT_THROW((void)j.dump(), json::Json::exception);
  EXPECT_EQ(json::dump(j), "{\n  \"input\": \"scan_\xef\xbf\xbd.png\"\n}\n");
}

TEST(JsonReader, NotAnObjectAndArrays) {
  EXPECT_EQ(error_of([] { json::ObjectReader(json::Json::array(), "c", "pile"); }), "c: pile: must be a JSON object");
  const json::Json a = json::parse("[1, 2, \"x\"]", "c");
  EXPECT_EQ(error_of([&] { json::to_numbers(a, "c", "t", 3); }), "c: t[2]: must be a number");
  EXPECT_EQ(error_of([&] { json::to_numbers(a, "c", "t", 2); }), "c: t: must hold 2 numbers, not 3");
}

TEST(JsonReader, FilesMissingOrMalformedNameThePath) {
  EXPECT_EQ(error_of([] { json::read_file("/nonexistent/x.json"); }), "/nonexistent/x.json: cannot open file");
  const std::string path = testing::TempDir() + "fge_json_test_bad.json";
  std::ofstream(path) << "{\"a\": ";
  EXPECT_NE(error_of([&] { json::read_file(path); }).find(path + ": malformed JSON"), std::string::npos);
  std::remove(path.c_str());
}

}  // namespace
}  // namespace fge
