#include "io/json_fields.h"

#include <gtest/gtest.h>

namespace lumitree {
namespace {

using nlohmann::json;

std::string FirstError(const std::function<void(JsonFields&)>& read) {
  JsonFields r("f.json");
  read(r);
  return r.failed() ? r.status().message() : "";
}

TEST(JsonFields, IntegersAreCheckedForTypeWidthAndRange) {
  const json doc = {{"small", 48},
                    {"wraps", 4294967344ll},
                    {"huge", 18446744073709551615ull},
                    {"real", 48.0},
                    {"text", "48"}};
  JsonFields r("f.json");
  EXPECT_EQ(r.Integer(doc, "small", "small", 1, 100), 48);
  EXPECT_FALSE(r.failed());
  EXPECT_EQ(r.Integer(doc, "absent", "absent", 1, 100, 7), 7);
  EXPECT_FALSE(r.failed());
  for (const char* key : {"wraps", "huge", "real", "text", "absent"}) {
    const std::string e = FirstError(
        [&](JsonFields& f) { f.Integer(doc, key, std::string("x.") + key, 1, 1 << 16); });
    EXPECT_EQ(e.rfind(std::string("f.json: x.") + key + ": ", 0), 0u) << e;
    if (std::string(key) != "absent") {
      EXPECT_NE(e.find("expected an integer in [1, 65536]"), std::string::npos) << e;
    }
  }
}

TEST(JsonFields, NumbersAreFiniteAndInsideTheirRange) {
  const json doc = {{"zero", 0.0}, {"one", 1.0}, {"neg", -1.0}, {"null", nullptr}};
  const NumberRange unit{0.0, 1.0, /*lo_open=*/true};
  EXPECT_EQ(unit.ToString(), "(0, 1]");
  JsonFields r("f.json");
  EXPECT_EQ(r.Number(doc, "one", "one", unit), 1.0);
  EXPECT_EQ(r.Number(doc, "absent", "absent", unit, 0.5), 0.5);
  EXPECT_FALSE(r.failed());
  for (const char* key : {"zero", "neg", "null"}) {
    const std::string e = FirstError([&](JsonFields& f) { f.Number(doc, key, key, unit); });
    EXPECT_NE(e.find(std::string(key) + ": expected a number in (0, 1]"), std::string::npos) << e;
  }
  EXPECT_FALSE(NumberRange{}.Contains(std::numeric_limits<double>::quiet_NaN()));
  EXPECT_FALSE(NumberRange{}.Contains(std::numeric_limits<double>::infinity()));
}

TEST(JsonFields, StringsAndContainers) {
  const json doc = {{"split", "val"}, {"kind", 3}, {"list", {1, 2}}, {"obj", {{"a", 1}}}};
  EXPECT_NE(FirstError([&](JsonFields& f) {
              f.String(doc, "split", "split", {"train", "test"});
            }).find("split: expected a string, one of \"train\" \"test\" (got \"val\")"),
            std::string::npos);
  EXPECT_NE(FirstError([&](JsonFields& f) {
              f.String(doc, "kind", "kind", {});
            }).find("kind: expected a string (got 3)"),
            std::string::npos);
  EXPECT_NE(FirstError([&](JsonFields& f) {
              f.Object(doc, "list", "list", true);
            }).find("list: expected an object"),
            std::string::npos);
  EXPECT_NE(FirstError([&](JsonFields& f) {
              f.Array(doc, "obj", "obj", true);
            }).find("obj: expected a list"),
            std::string::npos);
  JsonFields r("f.json");
  EXPECT_EQ(r.Object(doc, "absent", "absent", false), nullptr);
  EXPECT_FALSE(r.failed());
  // A long value is shortened in the message, so that a hostile file cannot flood the terminal.
  const json big = {{"s", std::string(10000, 'x')}};
  EXPECT_LT(FirstError([&](JsonFields& f) { f.String(big, "s", "s", {"a"}); }).size(), 200u);
}

}  // namespace
}  // namespace lumitree
