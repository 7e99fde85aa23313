// vsgrasp-estop: the sender in process on memq:// (copies, spacing, the
// message), the program on a private udpm bus (a decodable estop_t arrives),
// and its argument errors.

#include <gtest/gtest.h>

#include <chrono>
#include <cstdlib>
#include <lcm/lcm-cpp.hpp>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "lcmtypes/channels.h"
#include "tests/tools/private_lcm_url.h"
#include "tests/tools/run_command.h"
#include "tools/estop/estop_sender.h"
#include "vsgrasp_lcm/estop_t.hpp"

namespace vsgrasp {
namespace {

struct Received {
  std::vector<vsgrasp_lcm::estop_t> messages;
  void On(const lcm::ReceiveBuffer* rbuf, const std::string&) {
    vsgrasp_lcm::estop_t m;
    // Decoded by hand from the raw bytes: what any receiver gets.
    ASSERT_GE(m.decode(rbuf->data, 0, rbuf->data_size), 0);
    messages.push_back(m);
  }
};

TEST(EstopSender, PublishesIdenticalCopiesOver100ms) {
  auto lcm = std::make_unique<lcm::LCM>("memq://");
  Received got;
  lcm->subscribe(channels::kEstop, &Received::On, &got);
  estop::EstopRequest request;
  request.reason = "person in the workspace";
  const auto start = std::chrono::steady_clock::now();
  const vsgrasp_lcm::estop_t sent = estop::SendEstop(lcm.get(), request);
  const double took_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  EXPECT_GE(took_s, 0.09);
  EXPECT_LT(took_s, 1.0);
  while (lcm->handleTimeout(0) > 0) {
  }
  ASSERT_EQ(got.messages.size(), 5u);
  for (const auto& m : got.messages) {
    EXPECT_TRUE(m.engaged);
    EXPECT_EQ(m.source, "vsgrasp-estop");
    EXPECT_EQ(m.reason, "person in the workspace");
    EXPECT_EQ(m.utime, sent.utime);
  }
  const auto j = nlohmann::json::parse(estop::EstopJson(sent, request));
  EXPECT_EQ(j["channel"], "ESTOP");
  EXPECT_EQ(j["copies"], 5);
  EXPECT_TRUE(j["engaged"].get<bool>());
}

TEST(EstopSender, ReleaseHasADefaultReason) {
  estop::EstopRequest request;
  request.engaged = false;
  const vsgrasp_lcm::estop_t m = estop::MakeEstop(request, 5);
  EXPECT_FALSE(m.engaged);
  EXPECT_EQ(m.reason, "released from the command line");
  EXPECT_EQ(m.utime, 5);
}

TEST(EstopCli, ArgumentErrorsAndHelp) {
  EXPECT_EQ(test::RunTool("vsgrasp-estop", "--help").exit_code, 0);
  EXPECT_NE(test::RunTool("vsgrasp-estop", "--help").out.find("--release"), std::string::npos);
  for (const std::string args : {"--reason", "--now", "stop", "--reason ''"}) {
    const auto r = test::RunTool("vsgrasp-estop", args);
    EXPECT_EQ(r.exit_code, 2) << args << ": " << r.err;
    EXPECT_EQ(r.err.rfind("vsgrasp-estop: error: ", 0), 0u) << r.err;
  }
}

TEST(EstopCli, ThePublishedMessageDecodes) {
  const std::string url = test::PrivateUdpmUrl();
  lcm::LCM lcm(url);
  ASSERT_TRUE(lcm.good()) << url;
  Received got;
  lcm.subscribe(channels::kEstop, &Received::On, &got);
  // The child takes the URL from the environment; never the default bus,
  // where a running system would take the stop.
  setenv("LCM_DEFAULT_URL", url.c_str(), 1);
  const auto sent = test::RunTool("vsgrasp-estop", "--release --reason 'all clear'");
  unsetenv("LCM_DEFAULT_URL");
  ASSERT_EQ(sent.exit_code, 0) << sent.err;
  const auto j = nlohmann::json::parse(sent.out);
  EXPECT_FALSE(j["engaged"].get<bool>());
  EXPECT_EQ(j["source"], "vsgrasp-estop");
  EXPECT_EQ(j["reason"], "all clear");
  for (int i = 0; i < 50 && got.messages.size() < 5; ++i) lcm.handleTimeout(20);
  ASSERT_GE(got.messages.size(), 1u);
  EXPECT_FALSE(got.messages[0].engaged);
  EXPECT_EQ(got.messages[0].source, "vsgrasp-estop");
  EXPECT_EQ(got.messages[0].reason, "all clear");
  EXPECT_EQ(got.messages[0].utime, j["utime"].get<int64_t>());
}

}  // namespace
}  // namespace vsgrasp
