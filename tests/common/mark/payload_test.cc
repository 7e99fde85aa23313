#include "common/mark/payload.h"

#include <gtest/gtest.h>

#include <random>
#include <stdexcept>
#include <string>

namespace vsgrasp {
namespace {

TEST(PayloadTest, DecodesTheMethodExample) {
  const PayloadDecodeResult r = DecodePayload("Cu108*08*12gMmf");
  ASSERT_TRUE(r.ok) << r.error;
  EXPECT_EQ(r.payload.name, "Cu");
  EXPECT_EQ(r.payload.serial, '1');
  EXPECT_EQ(r.payload.length_cm, 8);
  EXPECT_EQ(r.payload.width_cm, 8);
  EXPECT_EQ(r.payload.height_cm, 12);
  EXPECT_EQ(r.payload.material, Material::kGlass);
  EXPECT_EQ(r.payload.force, Force::kMiddle);
  EXPECT_EQ(r.payload.position, GraspPosition::kMiddle);
  EXPECT_EQ(r.payload.orientation, GraspOrientation::kFront);
  EXPECT_FALSE(r.payload.diameter_mm.has_value());
  EXPECT_EQ(EncodePayload(r.payload), "Cu108*08*12gMmf");
}

TEST(PayloadTest, VersionOneCarriesTheDiameter) {
  const PayloadDecodeResult r = DecodePayload("Cu108*08*12gMmf;v1;D080");
  ASSERT_TRUE(r.ok) << r.error;
  ASSERT_TRUE(r.payload.diameter_mm.has_value());
  EXPECT_EQ(*r.payload.diameter_mm, 80);
  EXPECT_EQ(EncodePayload(r.payload), "Cu108*08*12gMmf;v1;D080");
  EXPECT_EQ(EncodeCanonicalPayload(r.payload), "Cu108*08*12gMmf");
}

TEST(PayloadTest, LaterVersionsKeepTheCanonicalPartReadable) {
  const PayloadDecodeResult r = DecodePayload("Cu108*08*12gMmf;v2;anything;here");
  ASSERT_TRUE(r.ok) << r.error;
  EXPECT_EQ(r.payload.length_cm, 8);
  EXPECT_EQ(r.payload.unknown_extension, ";v2;anything;here");
  EXPECT_FALSE(r.payload.diameter_mm.has_value());
  EXPECT_EQ(EncodePayload(r.payload), "Cu108*08*12gMmf;v2;anything;here");
}

// Every combination of the enum fields, random names, serials and sizes, with and
// without the diameter: encode then decode gives the struct back, and decode then
// encode gives the text back.
TEST(PayloadTest, RoundTripsRandomPayloads) {
  std::mt19937 rng(12345);
  const std::string letters = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz";
  const std::string serials = "123456789" + letters;
  for (int m = 0; m < 6; ++m)
    for (int f = 0; f < 5; ++f)
      for (int pos = 0; pos < 3; ++pos)
        for (int o = 0; o < 5; ++o) {
          Payload p;
          p.name = {letters[rng() % letters.size()], letters[rng() % letters.size()]};
          p.serial = serials[rng() % serials.size()];
          p.length_cm = 1 + rng() % 99;
          p.width_cm = 1 + rng() % 99;
          p.height_cm = 1 + rng() % 99;
          p.material = static_cast<Material>(m);
          p.force = static_cast<Force>(f);
          p.position = static_cast<GraspPosition>(pos);
          p.orientation = static_cast<GraspOrientation>(o);
          if (rng() % 2) p.diameter_mm = 1 + rng() % 999;
          const std::string text = EncodePayload(p);
          EXPECT_EQ(text.size(), p.diameter_mm ? 23u : 15u);
          const PayloadDecodeResult r = DecodePayload(text);
          ASSERT_TRUE(r.ok) << text << ": " << r.error;
          EXPECT_EQ(r.payload, p) << text;
          EXPECT_EQ(EncodePayload(r.payload), text);
        }
}

TEST(PayloadTest, EnumCodesAndNames) {
  EXPECT_EQ(MaterialCode(Material::kPaper), 'z');
  EXPECT_EQ(MaterialCode(Material::kMetal), 's');
  EXPECT_EQ(ForceCode(Force::kTiny), 'T');
  EXPECT_EQ(PositionCode(GraspPosition::kBottom), 'b');
  EXPECT_EQ(OrientationCode(GraspOrientation::kRight), 'r');
  EXPECT_STREQ(MaterialName(Material::kTextile), "textile");
  EXPECT_STREQ(ForceName(Force::kHuge), "huge");
  EXPECT_STREQ(PositionName(GraspPosition::kUpper), "upper");
  EXPECT_STREQ(OrientationName(GraspOrientation::kAbove), "above");
}

struct BadCase {
  const char* text;
  const char* field;
};

class PayloadRejectTest : public ::testing::TestWithParam<BadCase> {};

TEST_P(PayloadRejectTest, NamesTheBadField) {
  const BadCase c = GetParam();
  const PayloadDecodeResult r = DecodePayload(c.text);
  EXPECT_FALSE(r.ok) << c.text;
  EXPECT_EQ(r.field, c.field) << c.text << ": " << r.error;
  // The message starts with the field name so a user sees what is wrong.
  EXPECT_EQ(r.error.rfind(std::string(c.field) + ":", 0), 0u) << r.error;
}

INSTANTIATE_TEST_SUITE_P(
    EveryField, PayloadRejectTest,
    ::testing::Values(
        BadCase{"", "length_total"}, BadCase{"Cu108*08*12gMm", "length_total"},
        BadCase{"1u108*08*12gMmf", "name"}, BadCase{"C 108*08*12gMmf", "name"},
        BadCase{"Cu008*08*12gMmf", "serial"}, BadCase{"Cu*08*08*12gMmf", "serial"},
        BadCase{"Cu1x8*08*12gMmf", "length"}, BadCase{"Cu100*08*12gMmf", "length"},
        BadCase{"Cu110x08*12gMmf", "sizes"}, BadCase{"Cu110*0a*12gMmf", "width"},
        BadCase{"Cu110*00*12gMmf", "width"}, BadCase{"Cu110*08-12gMmf", "sizes"},
        BadCase{"Cu110*08*1 gMmf", "height"}, BadCase{"Cu110*08*00gMmf", "height"},
        BadCase{"Cu110*08*12GMmf", "material"}, BadCase{"Cu110*08*12xMmf", "material"},
        BadCase{"Cu110*08*12gmmf", "force"}, BadCase{"Cu110*08*12gXmf", "force"},
        BadCase{"Cu110*08*12gMMf", "position"}, BadCase{"Cu110*08*12gMxf", "position"},
        BadCase{"Cu110*08*12gMmF", "orientation"}, BadCase{"Cu110*08*12gMmx", "orientation"},
        BadCase{"Cu110*08*12gMmf ", "version"}, BadCase{"Cu110*08*12gMmf;v1", "version"},
        BadCase{"Cu110*08*12gMmf;v0;D080", "version"},
        BadCase{"Cu110*08*12gMmf;v01;D080", "version"},
        BadCase{"Cu110*08*12gMmf;x1;D080", "version"},
        BadCase{"Cu110*08*12gMmf;v1;D80", "diameter_mm"},
        BadCase{"Cu110*08*12gMmf;v1;D0800", "diameter_mm"},
        BadCase{"Cu110*08*12gMmf;v1;d080", "diameter_mm"},
        BadCase{"Cu110*08*12gMmf;v1;D000", "diameter_mm"},
        BadCase{"Cu110*08*12gMmf;v1;", "diameter_mm"}),
    // Stable names (index and field): without them GoogleTest prints the
    // struct's bytes, pointers included, so ctest's names change every build.
    [](const ::testing::TestParamInfo<BadCase>& info) {
      return std::to_string(info.index) + "_" + info.param.field;
    });

TEST(PayloadTest, RejectsControlBytesWithAReadableMessage) {
  const std::string text(
      "Cu1\x01"
      "0*08*12gMmf",
      15);
  const PayloadDecodeResult r = DecodePayload(text);
  EXPECT_FALSE(r.ok);
  EXPECT_EQ(r.field, "length");
  EXPECT_NE(r.error.find("\\x01"), std::string::npos) << r.error;
}

void ExpectEncodeThrowsNaming(const Payload& p, const std::string& field) {
  try {
    EncodePayload(p);
    ADD_FAILURE() << "no exception for bad " << field;
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find(field), std::string::npos) << e.what();
  }
}

TEST(PayloadTest, EncodeRejectsBadStructs) {
  Payload good = DecodePayload("Cu108*08*12gMmf").payload;
  Payload p = good;
  p.name = "C";
  ExpectEncodeThrowsNaming(p, "name");
  p = good;
  p.name = "C3";
  ExpectEncodeThrowsNaming(p, "name");
  p = good;
  p.serial = '0';
  ExpectEncodeThrowsNaming(p, "serial");
  p = good;
  p.length_cm = 100;
  ExpectEncodeThrowsNaming(p, "length");
  p = good;
  p.width_cm = 0;
  ExpectEncodeThrowsNaming(p, "width");
  p = good;
  p.height_cm = -3;
  ExpectEncodeThrowsNaming(p, "height");
  p = good;
  p.material = static_cast<Material>(17);
  ExpectEncodeThrowsNaming(p, "material");
  p = good;
  p.force = static_cast<Force>(9);
  ExpectEncodeThrowsNaming(p, "force");
  p = good;
  p.position = static_cast<GraspPosition>(5);
  ExpectEncodeThrowsNaming(p, "position");
  p = good;
  p.orientation = static_cast<GraspOrientation>(7);
  ExpectEncodeThrowsNaming(p, "orientation");
  p = good;
  p.diameter_mm = 1000;
  ExpectEncodeThrowsNaming(p, "diameter_mm");
  p = good;
  p.unknown_extension = ";v1;D080";
  ExpectEncodeThrowsNaming(p, "version");
  p = good;
  p.unknown_extension = "junk";
  ExpectEncodeThrowsNaming(p, "version");
}

TEST(PayloadTest, KnownBitsAreSharedByEveryValidPayload) {
  const auto bits = CanonicalPayloadKnownBits();
  EXPECT_EQ(bits[5][0], 0xFF);
  EXPECT_EQ(bits[5][1], '*');
  EXPECT_EQ(bits[8][1], '*');
  EXPECT_EQ(bits[3][0], 0xF0);  // a digit: 0x30..0x39
  EXPECT_EQ(bits[3][1], 0x30);
  EXPECT_EQ(bits[0][0], 0xC0);  // a letter: 0x41..0x5A, 0x61..0x7A
  EXPECT_EQ(bits[0][1], 0x40);
  // Every valid payload matches; flipping any known bit makes it invalid.
  for (const char* text : {"Cu108*08*12gMmf", "zZ999*99*99tTbr", "Ab101*01*01pHua"}) {
    ASSERT_TRUE(DecodePayload(text).ok) << text;
    for (int i = 0; i < kCanonicalPayloadBytes; ++i) {
      EXPECT_EQ(std::uint8_t(text[i]) & bits[size_t(i)][0], bits[size_t(i)][1])
          << text << " byte " << i;
      for (int b = 0; b < 8; ++b) {
        if (!((bits[size_t(i)][0] >> b) & 1)) continue;
        std::string t(text);
        t[size_t(i)] = char(t[size_t(i)] ^ (1 << b));
        EXPECT_FALSE(DecodePayload(t).ok) << t;
      }
    }
  }
}

}  // namespace
}  // namespace vsgrasp
