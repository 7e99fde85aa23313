#include "perception/perception_settings.h"

#include <gtest/gtest.h>

#include <string>

namespace vsgrasp {
namespace {

using settings::SettingsError;
using settings::TreeFromYaml;

settings::Tree Tree(const MarkDetectorConfig& c) { return MarkDetectorSettings().Write(c); }

TEST(PerceptionSettingsTest, EveryKnobRoundTripsThroughYaml) {
  MarkDetectorConfig c;
  c.ring.max_mahalanobis = 2.75;
  c.ring.colour.mean = cv::Vec2d(0.08, 0.2);
  c.ring.colour.covariance = cv::Matx22d(0.004, 0.001, 0.001, 0.005);
  c.code.qr_decoders = {QrDecoder::kWeChatThenZbar, QrDecoder::kGrid};
  c.code.refine = false;
  c.failed_retry_frames = 3;
  const std::string yaml = MarkDetectorSettingsYaml(c);
  MarkDetectorConfig back;
  MarkDetectorSettings().Read(TreeFromYaml(yaml, "written"), &back);
  EXPECT_EQ(Tree(back), Tree(c)) << yaml;
  EXPECT_NE(Tree(back), Tree(MarkDetectorConfig()));
}

TEST(PerceptionSettingsTest, ShippedDefaultFileIsTheBuiltInDefault) {
  MarkDetectorConfig from_file;
  settings::ReadFile(std::string(VSGRASP_SOURCE_DIR) + "/config/perception/default.yaml",
                     MarkDetectorSettings(), &from_file);
  EXPECT_EQ(Tree(from_file), Tree(MarkDetectorConfig()))
      << "config/perception/default.yaml is out of date: regenerate it with "
         "vsgrasp-perception --print-config";
}

std::string Error(const std::string& yaml) {
  MarkDetectorConfig c;
  try {
    MarkDetectorSettings().Read(TreeFromYaml(yaml, "t"), &c);
  } catch (const SettingsError& e) {
    return e.what();
  }
  return "";
}

TEST(PerceptionSettingsTest, BadValuesNameTheKey) {
  EXPECT_EQ(Error("ring: {max_mahalanobis: 0}\n"),
            "ring.max_mahalanobis: 0.0 is outside [0.5, 20.0]");
  EXPECT_EQ(Error("code: {qr_decoders: [grid, quirc]}\n"),
            "code.qr_decoders[1]: expected one of grid | wechat | zbar | wechat+zbar, got 'quirc'");
  EXPECT_EQ(Error("ring: {colour: {covariance: [[0.01, 0.02], [0.0, 0.01]]}}\n"),
            "ring.colour.covariance: must be symmetric positive definite");
  EXPECT_EQ(Error("ring: {colour: {mean: [0.1]}}\n"), "ring.colour.mean: expected [r, g]");
  EXPECT_EQ(Error("ring: {colour: {hue: 3}}\n"),
            "ring.colour.hue: unknown setting (known here: mean, covariance)");
  EXPECT_EQ(Error("code: {refine_iterations: -1}\n"),
            "code.refine_iterations: -1 is outside [0, 100]");
  EXPECT_NE(Error("threshold: 3\n").find("threshold: unknown setting"), std::string::npos);
}

}  // namespace
}  // namespace vsgrasp
