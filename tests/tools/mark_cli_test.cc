// Tests of the vsgrasp-mark tool (tools/mark). Kept with the perception tests
// because the tool is a thin shell over common/mark/mark.h.

#include <gtest/gtest.h>

#include <cstdio>
#include <fstream>
#include <iterator>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/wechat_qrcode.hpp>
#include <string>
#include <vector>

#include "common/mark/mark.h"
#include "common/mark/registry.h"
#include "tests/tools/run_command.h"

namespace vsgrasp {
namespace {

using test::RunTool;

std::string Temp(const std::string& name) {
  return ::testing::TempDir() + "/vsgrasp_mark_cli_" + name;
}

std::vector<std::uint8_t> ReadBytes(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

TEST(MarkCliTest, WritesSvgAtTrueScale) {
  const std::string out = Temp("a.svg");
  const auto r =
      RunTool("vsgrasp-mark", "--payload 'Cu108*08*12gMmf' --diameter-mm 60 --out " + out);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const std::vector<std::uint8_t> bytes = ReadBytes(out);
  const std::string svg(bytes.begin(), bytes.end());
  EXPECT_NE(svg.find("width=\"60.0000mm\""), std::string::npos);
  std::remove(out.c_str());
}

TEST(MarkCliTest, WritesPngWithDpiThatDecodes) {
  const std::string out = Temp("b.png");
  const auto r = RunTool("vsgrasp-mark",
                         "--payload 'Cu108*08*12gMmf' --diameter-mm 50 --dpi 200 --embed-diameter "
                         "--margin-mm 2 --out " +
                             out);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const std::vector<std::uint8_t> png = ReadBytes(out);
  EXPECT_EQ(PngPixelsPerMetre(png), 7874u);  // 200 dpi
  const cv::Mat image = cv::imdecode(png, cv::IMREAD_COLOR);
  EXPECT_EQ(image.cols, 425);  // 54 mm at 200 dpi
  cv::wechat_qrcode::WeChatQRCode decoder;
  const std::vector<std::string> found = decoder.detectAndDecode(image);
  ASSERT_EQ(found.size(), 1u);
  EXPECT_EQ(found[0], "Cu108*08*12gMmf;v1;D050");
  std::remove(out.c_str());
}

TEST(MarkCliTest, InvalidPayloadExitsTwoNamingTheField) {
  const std::string out = Temp("c.svg");
  const auto r =
      RunTool("vsgrasp-mark", "--payload 'Cu108*08*12gMxf' --diameter-mm 80 --out " + out);
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("position"), std::string::npos) << r.err;
  EXPECT_TRUE(ReadBytes(out).empty());  // nothing written
  const auto inconsistent =
      RunTool("vsgrasp-mark", "--payload 'Cu108*08*12gMmf;v1;D070' --diameter-mm 80 --out " + out);
  EXPECT_EQ(inconsistent.exit_code, 2);
  EXPECT_NE(inconsistent.err.find("70"), std::string::npos) << inconsistent.err;
  EXPECT_EQ(
      RunTool("vsgrasp-mark", "--payload 'Cu108*08*12gMmf' --diameter-mm 80 --out x.jpg").exit_code,
      2);
  EXPECT_EQ(RunTool("vsgrasp-mark", "--payload 'Cu108*08*12gMmf' --diameter-mm abc --out " + out)
                .exit_code,
            2);
  EXPECT_EQ(RunTool("vsgrasp-mark", "--payload 'Cu108*08*12gMmf' --out " + out).exit_code, 2);
  EXPECT_EQ(RunTool("vsgrasp-mark", "--bogus").exit_code, 2);
}

TEST(MarkCliTest, AprilTagVariantUpdatesTheRegistry) {
  const std::string out = Temp("tag.svg");
  const std::string reg = Temp("registry.json");
  std::remove(reg.c_str());
  auto r = RunTool("vsgrasp-mark", "--apriltag 5 --payload 'Cu108*08*12gMmf' --registry " + reg +
                                       " --diameter-mm 80 --out " + out);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  r = RunTool("vsgrasp-mark", "--apriltag 9 --payload 'Bo201*07*25pLua' --registry " + reg +
                                  " --diameter-mm 80 --out " + out);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  TagRegistry registry = TagRegistry::Load(reg);
  EXPECT_EQ(registry.Lookup(5).value(), "Cu108*08*12gMmf");
  EXPECT_EQ(registry.Lookup(9).value(), "Bo201*07*25pLua");
  // Remapping an id needs --replace.
  r = RunTool("vsgrasp-mark", "--apriltag 5 --payload 'Cu208*08*12gMmf' --registry " + reg +
                                  " --diameter-mm 80 --out " + out);
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("--replace"), std::string::npos) << r.err;
  r = RunTool("vsgrasp-mark", "--apriltag 5 --payload 'Cu208*08*12gMmf' --replace --registry " +
                                  reg + " --diameter-mm 80 --out " + out);
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(TagRegistry::Load(reg).Lookup(5).value(), "Cu208*08*12gMmf");
  EXPECT_EQ(RunTool("vsgrasp-mark", "--apriltag 600 --diameter-mm 80 --out " + out).exit_code, 2);
  std::remove(out.c_str());
  std::remove(reg.c_str());
}

}  // namespace
}  // namespace vsgrasp
