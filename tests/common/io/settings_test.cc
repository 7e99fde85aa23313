#include "common/io/settings.h"

#include <gtest/gtest.h>

#include <array>
#include <cstdio>
#include <fstream>
#include <string>

namespace vsgrasp::settings {
namespace {

enum class Mode { kFast, kCareful };

struct Inner {
  double gain = 0.5;
  int retries = 3;
};

struct Outer {
  double lift_cm = 8.0;
  bool retrace = true;
  Mode mode = Mode::kFast;
  Inner inner;
  double pose[2] = {1.0, 2.0};
};

SettingsTable<Inner> InnerTable() {
  SettingsTable<Inner> t;
  t.Number("gain", &Inner::gain, {0, 1}, "1/s", "proportional gain");
  t.Integer("retries", &Inner::retries, {0, 10}, "", "attempts before giving up");
  return t;
}

SettingsTable<Outer> OuterTable() {
  SettingsTable<Outer> t;
  t.Number("lift_cm", &Outer::lift_cm, {0, 30}, "cm", "how far to lift");
  t.Flag("retrace", &Outer::retrace, "drive back the way it came");
  t.Choice("mode", &Outer::mode, {{"fast", Mode::kFast}, {"careful", Mode::kCareful}}, "pace");
  t.Section("inner", &Outer::inner, InnerTable(), "the inner loop");
  t.Custom(
      "pose",
      [](const settings::Tree& v, Outer* o, const std::string& path) {
        if (!v.is_array() || v.size() != 2) throw SettingsError(path + ": expected [x, y]");
        for (int i = 0; i < 2; ++i) {
          o->pose[i] =
              SettingsTable<Outer>::ReadNumber(v[i], {}, path + "[" + std::to_string(i) + "]");
        }
      },
      [](const Outer& o) {
        return settings::Tree::array({o.pose[0], o.pose[1]});
      },
      "m", "where");
  return t;
}

std::string Message(const std::string& yaml) {
  Outer o;
  try {
    OuterTable().Read(TreeFromYaml(yaml, "test.yaml"), &o);
  } catch (const SettingsError& e) {
    return e.what();
  }
  return "";
}

TEST(SettingsTest, ReadsOnlyTheKeysGiven) {
  Outer o;
  OuterTable().Read(TreeFromYaml("lift_cm: 12.5\ninner:\n  retries: 7\n", "t"), &o);
  EXPECT_EQ(o.lift_cm, 12.5);
  EXPECT_EQ(o.inner.retries, 7);
  EXPECT_EQ(o.inner.gain, 0.5);  // untouched
  EXPECT_TRUE(o.retrace);
  EXPECT_EQ(o.mode, Mode::kFast);
}

TEST(SettingsTest, ReadsEveryKind) {
  Outer o;
  OuterTable().Read(
      TreeFromYaml("retrace: false\nmode: careful\npose: [3, -4.25]\ninner: {gain: 1}\n", "t"), &o);
  EXPECT_FALSE(o.retrace);
  EXPECT_EQ(o.mode, Mode::kCareful);
  EXPECT_EQ(o.pose[0], 3.0);
  EXPECT_EQ(o.pose[1], -4.25);
  EXPECT_EQ(o.inner.gain, 1.0);
}

TEST(SettingsTest, ErrorsNameTheKeyPath) {
  EXPECT_EQ(Message("lift_cm: 31\n"), "lift_cm: 31.0 is outside [0.0, 30.0]");
  EXPECT_EQ(Message("inner:\n  gian: 0.2\n"),
            "inner.gian: unknown setting (known here: gain, retries)");
  EXPECT_EQ(Message("retrace: maybe\n"), "retrace: expected true or false, got 'maybe'");
  EXPECT_EQ(Message("retrace: \"true\"\n"), "retrace: expected true or false, got 'true'");
  EXPECT_EQ(Message("mode: slow\n"), "mode: expected one of fast | careful, got 'slow'");
  EXPECT_EQ(Message("inner: {retries: 2.5}\n"), "inner.retries: expected an integer, got 2.5");
  EXPECT_EQ(Message("inner: {gain: .nan}\n"), "inner.gain: expected a finite number");
  EXPECT_EQ(Message("lift_cm: [1]\n"), "lift_cm: expected a number, got [1]");
  EXPECT_EQ(Message("inner: 3\n"), "inner: expected a mapping of keys, got 3");
  EXPECT_EQ(Message("pose: [1]\n"), "pose: expected [x, y]");
  EXPECT_EQ(Message("pose: [1, x]\n"), "pose[1]: expected a number, got 'x'");
  EXPECT_EQ(Message("lift_cm: 1\nlift_cm: 2\n"), "test.yaml: lift_cm: given twice");
  EXPECT_EQ(Message("- 1\n- 2\n"), "test.yaml: expected a mapping of keys at the top");
  EXPECT_NE(Message("lift_cm: [1\n").find("test.yaml:"), std::string::npos);
}

TEST(SettingsTest, WrittenYamlReadsBackBitForBit) {
  Outer o;
  o.lift_cm = 0.1 + 0.2;  // not the double nearest 0.3: needs 17 digits
  o.inner.gain = 1.0 / 3.0;
  o.mode = Mode::kCareful;
  o.pose[1] = -2.0;
  const SettingsTable<Outer> table = OuterTable();
  const std::string yaml = ToYaml(table.Write(o), table.Docs(), "effective settings\nof a test");
  EXPECT_NE(yaml.find("# effective settings\n# of a test\n"), std::string::npos) << yaml;
  EXPECT_NE(yaml.find("# how far to lift [cm]\nlift_cm: 0.30000000000000004\n"), std::string::npos)
      << yaml;
  EXPECT_NE(yaml.find("inner:\n  # proportional gain [1/s]\n  gain: 0.3333333333333333\n"),
            std::string::npos)
      << yaml;
  EXPECT_NE(yaml.find("# pace (fast | careful)\nmode: \"careful\"\n"), std::string::npos) << yaml;
  Outer back;
  table.Read(TreeFromYaml(yaml, "written"), &back);
  EXPECT_EQ(back.lift_cm, o.lift_cm);
  EXPECT_EQ(back.inner.gain, o.inner.gain);
  EXPECT_EQ(back.inner.retries, o.inner.retries);
  EXPECT_EQ(back.mode, o.mode);
  EXPECT_EQ(back.pose[1], -2.0);
}

TEST(SettingsTest, FormatNumberRoundTripsAndStaysAFloat) {
  EXPECT_EQ(FormatNumber(2.0), "2.0");
  EXPECT_EQ(FormatNumber(0.15), "0.15");
  EXPECT_EQ(FormatNumber(1e-3), "0.001");
  EXPECT_EQ(FormatNumber(1e300), "1e+300");
  for (double x : {0.1, 1.0 / 7.0, 816.09924, -3.0e-12, 6.02214076e23}) {
    EXPECT_EQ(std::strtod(FormatNumber(x).c_str(), nullptr), x) << FormatNumber(x);
  }
}

TEST(SettingsTest, LoadsJsonWithCommentsAndYamlFiles) {
  const std::string dir = ::testing::TempDir();
  const std::string json_path = dir + "/settings_test.json";
  const std::string yaml_path = dir + "/settings_test.yaml";
  std::ofstream(json_path)
      << "{\n  // a comment\n  \"lift_cm\": 3.5, \"inner\": {\"retries\": 1}\n}\n";
  std::ofstream(yaml_path) << "# a comment\nlift_cm: 4.5\n";
  Outer o;
  ReadFile(json_path, OuterTable(), &o);
  EXPECT_EQ(o.lift_cm, 3.5);
  EXPECT_EQ(o.inner.retries, 1);
  ReadFile(yaml_path, OuterTable(), &o);
  EXPECT_EQ(o.lift_cm, 4.5);
  EXPECT_EQ(o.inner.retries, 1);  // the second file changed only its key

  std::ofstream(yaml_path) << "lift_cm: 99\n";
  try {
    ReadFile(yaml_path, OuterTable(), &o);
    FAIL() << "no error";
  } catch (const SettingsError& e) {
    EXPECT_EQ(std::string(e.what()), yaml_path + ": lift_cm: 99.0 is outside [0.0, 30.0]");
  }
  EXPECT_THROW(ReadFile(dir + "/no_such_file.yaml", OuterTable(), &o), SettingsError);
  std::remove(json_path.c_str());
  std::remove(yaml_path.c_str());
}

struct Holder {
  std::array<Inner, 2> inners;
};

TEST(SettingsTest, AListReadsEachElementByItsTableAndChecksIt) {
  SettingsTable<Holder> t;
  t.List("inners", &Holder::inners, InnerTable(), "two loops",
         [](const Inner& in, const std::string& path) {
           if (in.retries > 5) throw SettingsError(path + ": too many retries");
         });
  Holder h;
  t.Read(TreeFromYaml("inners: [{gain: 0.25}, {retries: 4}]\n", "t"), &h);
  EXPECT_EQ(h.inners[0].gain, 0.25);
  EXPECT_EQ(h.inners[0].retries, 3);  // not given: kept
  EXPECT_EQ(h.inners[1].retries, 4);
  Holder back;
  t.Read(TreeFromYaml(ToYaml(t.Write(h), t.Docs(), "x"), "written"), &back);
  EXPECT_EQ(t.Write(back), t.Write(h));
  auto error = [&](const std::string& yaml) {
    try {
      t.Read(TreeFromYaml(yaml, "t"), &h);
    } catch (const SettingsError& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  EXPECT_EQ(error("inners: [{}]\n"), "inners: expected a list of 2 mappings");
  EXPECT_EQ(error("inners: [{}, {gian: 1}]\n"),
            "inners[1].gian: unknown setting (known here: gain, retries)");
  EXPECT_EQ(error("inners: [{retries: 6}, {}]\n"), "inners[0]: too many retries");
}

TEST(SettingsTest, EmptyYamlSetsNothing) {
  Outer o;
  OuterTable().Read(TreeFromYaml("# only a comment\n", "t"), &o);
  EXPECT_EQ(o.lift_cm, 8.0);
}

}  // namespace
}  // namespace vsgrasp::settings
