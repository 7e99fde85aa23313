// vsgrasp-plot on logs written with LCM's own C++ LogFile: every plot is made
// from the channels it needs, absent channels are reported as skipped, and a
// bad or cut-short log gives a clear message.

#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <fstream>
#include <lcm/lcm-cpp.hpp>
#include <nlohmann/json.hpp>
#include <string>

#include "tests/tools/run_command.h"
#include "vsgrasp_lcm/base_status_t.hpp"
#include "vsgrasp_lcm/ground_truth_t.hpp"
#include "vsgrasp_lcm/servo_status_t.hpp"

namespace vsgrasp {
namespace {

using test::RunTool;

template <typename Msg>
void Write(lcm::LogFile& log, const std::string& channel, int64_t utime, const Msg& msg) {
  std::vector<uint8_t> buf(msg.getEncodedSize());
  msg.encode(buf.data(), 0, buf.size());
  lcm::LogEvent event;
  event.eventnum = 0;
  event.timestamp = utime;
  event.channel = channel;
  event.datalen = static_cast<int32_t>(buf.size());
  event.data = buf.data();
  ASSERT_EQ(log.writeEvent(&event), 0);
}

class PlotTest : public ::testing::Test {
 protected:
  void SetUp() override {
    char dir[] = "/tmp/vsgrasp_plot_test_XXXXXX";
    ASSERT_NE(mkdtemp(dir), nullptr);
    dir_ = dir;
  }
  void TearDown() override { std::system(("rm -rf " + dir_).c_str()); }

  // A 10 s run: SEARCH, APPROACH with shrinking errors, then DONE.
  std::string WriteRunLog(bool servo, bool base, bool truth) {
    const std::string path = dir_ + "/run.log";
    lcm::LogFile log(path, "w");
    EXPECT_TRUE(log.good());
    for (int i = 0; i < 1000; ++i) {
      const int64_t utime = 1'000'000'000 + i * 10'000;
      const double s = i / 100.0;
      if (servo) {
        vsgrasp_lcm::servo_status_t m{};
        m.utime = utime;
        m.phase = s < 2 ? m.PHASE_SEARCH : s < 8 ? m.PHASE_APPROACH : m.PHASE_DONE;
        m.phase_name = "X";
        m.e1[0] = 0.2 * std::exp(-s);
        m.e1[1] = -0.1 * std::exp(-s);
        m.m00_px = 500 + 100 * s;
        m.m00_goal_px = 1200;
        m.e2_px = m.m00_px - m.m00_goal_px;
        m.qdot[1] = s < 8 ? 0.1 : 0.0;
        Write(log, "SERVO_STATUS", utime, m);
      }
      if (base && i % 2 == 0) {
        vsgrasp_lcm::base_status_t b{};
        b.utime = utime;
        b.x_m = 0.1 * s;
        b.y_m = 0.02 * s * s;
        Write(log, "BASE_STATUS", utime, b);
      }
      if (truth && i % 2 == 0) {
        vsgrasp_lcm::ground_truth_t g{};
        g.utime = utime;
        g.world_T_base.position_m[0] = 0.1 * s;
        g.world_T_base.orientation_wxyz[0] = 1;
        vsgrasp_lcm::object_state_t obj{};
        obj.id = "Cu1";
        obj.world_T_mark.position_m[0] = 1.5;
        obj.world_T_mark.position_m[1] = 0.3;
        g.objects.push_back(obj);
        g.num_objects = 1;
        Write(log, "SIM_GROUND_TRUTH", utime, g);
      }
    }
    return path;
  }

  std::string dir_;
};

bool IsPng(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  char magic[8] = {};
  in.read(magic, 8);
  return in.gcount() == 8 && std::string(magic + 1, 3) == "PNG";
}

TEST_F(PlotTest, MakesEveryPlotFromAFullLog) {
  const auto log = WriteRunLog(true, true, true);
  const auto r = RunTool("vsgrasp-plot", log + " --out " + dir_ + "/plots");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j["log"], log);
  ASSERT_EQ(j["plots"].size(), 5u) << r.out;
  EXPECT_TRUE(j["skipped"].empty());
  for (const char* name : {"features", "m00", "joint_rates", "phases", "path"}) {
    const std::string png = dir_ + "/plots/" + name + ".png";
    EXPECT_TRUE(IsPng(png)) << png;
  }
}

TEST_F(PlotTest, SkipsPlotsWhoseChannelsAreAbsentAndSaysWhy) {
  const auto log = WriteRunLog(false, true, false);
  const auto r = RunTool("vsgrasp-plot", log);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto j = nlohmann::json::parse(r.out);
  ASSERT_EQ(j["plots"].size(), 1u);
  EXPECT_TRUE(IsPng(dir_ + "/path.png"));  // default: next to the log
  EXPECT_EQ(j["skipped"]["features.png"], "no SERVO_STATUS in the log");
}

TEST_F(PlotTest, CutShortLogPlotsItsCompleteEventsWithAWarning) {
  const auto log = WriteRunLog(true, true, false);
  std::ifstream in(log, std::ios::binary);
  std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  std::ofstream(log, std::ios::binary | std::ios::trunc) << bytes.substr(0, bytes.size() - 37);
  const auto r = RunTool("vsgrasp-plot", log);
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.err.find("partial event"), std::string::npos) << r.err;
}

TEST_F(PlotTest, RejectsAFileThatIsNoLogAndALogWithoutOurChannels) {
  const std::string junk = dir_ + "/junk.log";
  std::ofstream(junk) << "this is not an LCM log\n";
  auto r = RunTool("vsgrasp-plot", junk);
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("is not an LCM log"), std::string::npos) << r.err;

  const std::string other = dir_ + "/other.log";
  {
    lcm::LogFile log(other, "w");
    vsgrasp_lcm::base_status_t b{};
    Write(log, "SOMETHING_ELSE", 1, b);
  }
  r = RunTool("vsgrasp-plot", other);
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("none on SERVO_STATUS"), std::string::npos) << r.err;

  r = RunTool("vsgrasp-plot", dir_ + "/absent.log");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("cannot read"), std::string::npos) << r.err;
}

TEST_F(PlotTest, ForeignMessageOnOurChannelIsSkippedNotFatal) {
  const auto log = WriteRunLog(false, true, false);
  {
    lcm::LogFile f(log, "a");
    vsgrasp_lcm::ground_truth_t wrong{};
    Write(f, "BASE_STATUS", 2'000'000'000, wrong);  // a ground_truth_t on BASE_STATUS
  }
  const auto r = RunTool("vsgrasp-plot", log);
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.err.find("did not decode"), std::string::npos) << r.err;
}

}  // namespace
}  // namespace vsgrasp
