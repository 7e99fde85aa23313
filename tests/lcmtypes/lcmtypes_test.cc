// The generated protocol: C++ round trips, malformed buffers are rejected, and
// the generated Python reads what C++ wrote (analysis scripts depend on it).

#include <gtest/gtest.h>
#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

#include "lcmtypes/channels.h"
#include "vsgrasp_lcm/heartbeat_t.hpp"
#include "vsgrasp_lcm/image_t.hpp"
#include "vsgrasp_lcm/mark_detections_t.hpp"
#include "vsgrasp_lcm/servo_status_t.hpp"

namespace vsgrasp {
namespace {

template <typename Msg>
std::vector<uint8_t> Encode(const Msg& msg) {
  std::vector<uint8_t> buf(msg.getEncodedSize());
  EXPECT_EQ(msg.encode(buf.data(), 0, buf.size()), static_cast<int>(buf.size()));
  return buf;
}

vsgrasp_lcm::mark_detections_t SampleDetections() {
  vsgrasp_lcm::mark_detections_t msg{};
  msg.utime = 1234567;
  msg.image_utime = 1200000;
  msg.image_seq = 42;
  msg.width = 640;
  msg.height = 480;
  msg.process_ms = 1.5;
  vsgrasp_lcm::mark_detection_t mark{};
  mark.center_px[0] = 320.25;
  mark.center_px[1] = 240.5;
  mark.m00_px = 5120.0;
  mark.code_type = vsgrasp_lcm::mark_detection_t::CODE_QR;
  mark.payload.valid = true;
  mark.payload.raw = "Cu108*08*12gMmf";
  mark.payload.name = "Cu";
  mark.payload.serial = '1';
  for (int i = 0; i < 4; ++i) {
    vsgrasp_lcm::mark_point_t p{};
    p.id = vsgrasp_lcm::mark_point_t::ID_CODE_CORNER + i;
    p.px[0] = 300 + 10 * i;
    p.px[1] = 220 + 5 * i;
    mark.points.push_back(p);
  }
  mark.num_points = static_cast<int32_t>(mark.points.size());
  msg.marks.push_back(mark);
  msg.num_marks = 1;
  return msg;
}

TEST(LcmTypesTest, NestedDetectionsRoundTrip) {
  const auto msg = SampleDetections();
  const auto buf = Encode(msg);
  vsgrasp_lcm::mark_detections_t back;
  ASSERT_EQ(back.decode(buf.data(), 0, buf.size()), static_cast<int>(buf.size()));
  ASSERT_EQ(back.num_marks, 1);
  EXPECT_EQ(back.marks[0].payload.raw, "Cu108*08*12gMmf");
  ASSERT_EQ(back.marks[0].num_points, 4);
  EXPECT_EQ(back.marks[0].points[3].id, 3);
  EXPECT_DOUBLE_EQ(back.marks[0].points[3].px[0], 330.0);
}

TEST(LcmTypesTest, TruncatedOrForeignBuffersAreRejected) {
  const auto buf = Encode(SampleDetections());
  vsgrasp_lcm::mark_detections_t back;
  // Every truncation fails to decode (negative return), never reads past the end.
  for (size_t n = 0; n < buf.size(); n += 7) {
    EXPECT_LT(back.decode(buf.data(), 0, n), 0) << "length " << n;
  }
  // A message of another type has another fingerprint.
  vsgrasp_lcm::heartbeat_t hb{};
  hb.process = "SIM";
  const auto hb_buf = Encode(hb);
  EXPECT_LT(back.decode(hb_buf.data(), 0, hb_buf.size()), 0);
}

TEST(LcmTypesTest, ImageDataSizeFollowsSizeField) {
  vsgrasp_lcm::image_t img{};
  img.width = 4;
  img.height = 2;
  img.stride = 12;
  img.pixel_format = vsgrasp_lcm::image_t::FORMAT_RGB8;
  img.data.assign(24, 7);
  img.size = 24;
  const auto buf = Encode(img);
  vsgrasp_lcm::image_t back;
  ASSERT_GT(back.decode(buf.data(), 0, buf.size()), 0);
  EXPECT_EQ(back.data.size(), 24u);
  EXPECT_EQ(back.data[23], 7);
}

TEST(LcmTypesTest, DefaultUrlHasTheLargeReceiveBuffer) {
  EXPECT_NE(std::string(channels::kDefaultLcmUrl).find("recv_buf_size=4194304"), std::string::npos);
}

TEST(LcmTypesTest, GeneratedPythonDecodesWhatCppEncoded) {
  const auto buf = Encode(SampleDetections());
  char path[] = "/tmp/vsgrasp_lcm_py_XXXXXX";
  const int fd = mkstemp(path);
  ASSERT_GE(fd, 0);
  ASSERT_EQ(write(fd, buf.data(), buf.size()), static_cast<ssize_t>(buf.size()));
  close(fd);
  const std::string script =
      "import sys; sys.path.insert(0, '" VSGRASP_PYTHON_DIR
      "'); "
      "from vsgrasp_lcm import mark_detections_t; "
      "m = mark_detections_t.decode(open('" +
      std::string(path) +
      "', 'rb').read()); "
      "print(m.image_seq, m.marks[0].payload.raw, m.marks[0].points[2].px[0])";
  const std::string cmd = std::string(VSGRASP_PYTHON3) + " -c \"" + script + "\"";
  FILE* pipe = popen(cmd.c_str(), "r");
  ASSERT_NE(pipe, nullptr);
  char line[256] = {0};
  ASSERT_NE(fgets(line, sizeof line, pipe), nullptr);
  EXPECT_EQ(pclose(pipe), 0);
  unlink(path);
  EXPECT_EQ(std::string(line), "42 Cu108*08*12gMmf 320.0\n");
}

}  // namespace
}  // namespace vsgrasp
