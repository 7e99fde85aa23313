// vsgrasp-task: argument errors and --help through the program; the follower
// and the canceller in process on LCM memq://, against a scripted controller
// that answers each TASK_REQUEST with a SERVO_STATUS sequence.

#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <cstdlib>
#include <lcm/lcm-cpp.hpp>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>
#include <thread>
#include <vector>

#include "common/io/cli.h"
#include "lcmtypes/channels.h"
#include "tests/tools/private_lcm_url.h"
#include "tests/tools/run_command.h"
#include "tools/task/task_cancel.h"
#include "tools/task/task_follower.h"
#include "vsgrasp_lcm/servo_status_t.hpp"
#include "vsgrasp_lcm/task_request_t.hpp"

namespace vsgrasp {
namespace {

using test::RunTool;
using vsgrasp_lcm::servo_status_t;
using vsgrasp_lcm::task_request_t;

TEST(TaskCli, HelpPrintsUsage) {
  const auto r = RunTool("vsgrasp-task", "--help");
  EXPECT_EQ(r.exit_code, 0);
  EXPECT_NE(r.out.find("vsgrasp-task fetch NAME+SERIAL"), std::string::npos);
  EXPECT_NE(r.out.find("vsgrasp-task cancel"), std::string::npos);
}

TEST(TaskCli, BadArgumentsExit2WithOneLine) {
  for (const std::string args :
       {"", "fly Cu1", "fetch", "fetch C1", "fetch Cu0", "fetch Cu12", "fetch 1u1", "fetch Cu1 Bo2",
        "fetch Cu1 --deliver 1,2", "fetch Cu1 --deliver 1,2,x", "fetch Cu1 --deliver 1,2,3,4",
        "fetch Cu1 --deliver", "fetch Cu1 --timeout 0", "fetch Cu1 --timeout -3",
        "fetch Cu1 --speed 2", "cancel --wait 0", "cancel now"}) {
    const auto r = RunTool("vsgrasp-task", args);
    EXPECT_EQ(r.exit_code, 2) << "'" << args << "': " << r.err;
    EXPECT_EQ(r.err.rfind("vsgrasp-task: error: ", 0), 0u) << r.err;
    EXPECT_EQ(r.out, "") << args;
  }
  EXPECT_NE(RunTool("vsgrasp-task", "fetch Cu0").err.find("NAME+SERIAL"), std::string::npos);
  EXPECT_NE(RunTool("vsgrasp-task", "fetch Cu1 --deliver 1,2").err.find("X,Y,YAW"),
            std::string::npos);
}

TEST(TaskArgs, ObjectAndDeliveryPose) {
  task::FetchRequest r;
  task::ParseObjectId("Wb1", &r);
  EXPECT_EQ(r.object_name, "Wb");
  EXPECT_EQ(r.object_serial, '1');
  task::ParseObjectId("Cuz", &r);
  EXPECT_EQ(r.object_serial, 'z');
  task::ParseDeliverPose("0.5,-1,1.57", &r);
  EXPECT_DOUBLE_EQ(r.deliver_x_m, 0.5);
  EXPECT_DOUBLE_EQ(r.deliver_y_m, -1);
  EXPECT_DOUBLE_EQ(r.deliver_yaw_rad, 1.57);
  EXPECT_THROW(task::ParseDeliverPose("nan,0,0", &r), cli::CliError);
  EXPECT_THROW(task::ParseObjectId("Cu-", &r), cli::CliError);
}

// Plays the controller: records each TASK_REQUEST and answers a FETCH with
// `script` (phase, failure reason) as statuses of that task, all at once (memq
// queues them; the follower takes them in order).
class ScriptedController {
 public:
  explicit ScriptedController(lcm::LCM* lcm) : lcm_(lcm) {
    lcm_->subscribe(channels::kTaskRequest, &ScriptedController::OnTask, this);
  }
  std::vector<std::pair<int, std::string>> script;
  int ignore_fetches = 0;  // this many FETCHes go unanswered (lost)
  std::vector<task_request_t> requests;

  void Publish(int64_t task_id, int phase, const std::string& reason = "") {
    servo_status_t s{};
    s.task_id = task_id;
    s.phase = static_cast<int8_t>(phase);
    s.phase_name = ServoPhaseName(phase);
    s.failure_reason = reason;
    lcm_->publish(channels::kServoStatus, &s);
  }

 private:
  void OnTask(const lcm::ReceiveBuffer*, const std::string&, const task_request_t* t) {
    requests.push_back(*t);
    if (t->action == task_request_t::ACTION_CANCEL) {
      Publish(t->task_id, servo_status_t::PHASE_IDLE);
      return;
    }
    if (ignore_fetches > 0) {
      --ignore_fetches;
      Publish(0, servo_status_t::PHASE_IDLE);  // the idle controller's status
      return;
    }
    for (const auto& [phase, reason] : script) Publish(t->task_id, phase, reason);
  }
  lcm::LCM* lcm_;
};

class TaskFollowerTest : public ::testing::Test {
 protected:
  TaskFollowerTest() : lcm_(std::make_unique<lcm::LCM>("memq://")), controller_(lcm_.get()) {}

  task::TaskOutcome Run(double timeout_s, std::function<bool()> cancel = nullptr) {
    task::FetchRequest r;
    task::ParseObjectId("Cu1", &r);
    task::ParseDeliverPose("1,2,0.5", &r);
    r.timeout_s = timeout_s;
    task::TaskFollower follower(lcm_.get(), r, 77);
    return follower.Run(cancel);
  }
  int CountActions(int8_t action) const {
    int n = 0;
    for (const auto& t : controller_.requests) n += t.action == action;
    return n;
  }

  std::unique_ptr<lcm::LCM> lcm_;
  ScriptedController controller_;
};

TEST_F(TaskFollowerTest, SuccessPrintsOneJsonLineAndExits0) {
  controller_.script = {{servo_status_t::PHASE_SEARCH, ""},
                        {servo_status_t::PHASE_APPROACH, ""},
                        {servo_status_t::PHASE_GRASP, ""},
                        {servo_status_t::PHASE_DELIVER, ""},
                        {servo_status_t::PHASE_DONE, ""}};
  const task::TaskOutcome o = Run(5.0);
  EXPECT_EQ(o.ExitCode(), 0);
  const auto j = nlohmann::json::parse(o.Json());
  EXPECT_EQ(j["outcome"], "success");
  EXPECT_EQ(j["object"], "Cu");
  EXPECT_EQ(j["serial"], "1");
  EXPECT_TRUE(j["failure_reason"].is_null());
  EXPECT_EQ(j["final_phase"], "DONE");
  EXPECT_EQ(j["task_id"], 77);
  EXPECT_TRUE(j["acknowledged"].get<bool>());
  EXPECT_GE(j["elapsed_s"].get<double>(), 0.0);
  EXPECT_LT(j["elapsed_s"].get<double>(), 5.0);
  EXPECT_EQ(o.Json().find('\n'), std::string::npos);
  // The FETCH as sent.
  ASSERT_EQ(CountActions(task_request_t::ACTION_FETCH), 1);
  const task_request_t& t = controller_.requests[0];
  EXPECT_EQ(t.task_id, 77);
  EXPECT_EQ(t.object_name, "Cu");
  EXPECT_EQ(t.object_serial, '1');
  EXPECT_DOUBLE_EQ(t.deliver_x_m, 1.0);
  EXPECT_DOUBLE_EQ(t.deliver_y_m, 2.0);
  EXPECT_DOUBLE_EQ(t.deliver_yaw_rad, 0.5);
  EXPECT_EQ(CountActions(task_request_t::ACTION_CANCEL), 0);
}

TEST_F(TaskFollowerTest, FailureCarriesTheControllersReasonAndExits1) {
  controller_.script = {{servo_status_t::PHASE_SEARCH, ""},
                        {servo_status_t::PHASE_FAILED, "mark not found after 3 surveys"}};
  const task::TaskOutcome o = Run(5.0);
  EXPECT_EQ(o.ExitCode(), 1);
  const auto j = nlohmann::json::parse(o.Json());
  EXPECT_EQ(j["outcome"], "failure");
  EXPECT_EQ(j["failure_reason"], "controller FAILED: mark not found after 3 surveys");
  EXPECT_EQ(j["final_phase"], "FAILED");
}

TEST_F(TaskFollowerTest, ALostFetchIsSentAgainUntilEchoed) {
  controller_.ignore_fetches = 1;
  controller_.script = {{servo_status_t::PHASE_DONE, ""}};
  const task::TaskOutcome o = Run(5.0);
  EXPECT_EQ(o.ExitCode(), 0) << o.Json();
  EXPECT_EQ(CountActions(task_request_t::ACTION_FETCH), 2);
}

TEST_F(TaskFollowerTest, TimeoutCancelsTheTaskAndExits4) {
  controller_.script = {{servo_status_t::PHASE_SEARCH, ""}};  // and never further
  const task::TaskOutcome o = Run(0.3);
  EXPECT_EQ(o.ExitCode(), 4);
  const auto j = nlohmann::json::parse(o.Json());
  EXPECT_EQ(j["outcome"], "timeout");
  EXPECT_EQ(j["final_phase"], "SEARCH");
  EXPECT_NE(j["failure_reason"].get<std::string>().find("in phase SEARCH"), std::string::npos);
  EXPECT_GE(j["elapsed_s"].get<double>(), 0.3);
  lcm_->handleTimeout(0);
  while (lcm_->handleTimeout(0) > 0) {
  }
  ASSERT_GE(CountActions(task_request_t::ACTION_CANCEL), 1);
  EXPECT_EQ(controller_.requests.back().task_id, 77);
}

TEST_F(TaskFollowerTest, NoControllerIsATimeoutThatSaysSo) {
  controller_.ignore_fetches = 1000;
  const task::TaskOutcome o = Run(0.3);
  EXPECT_EQ(o.ExitCode(), 4);
  const auto j = nlohmann::json::parse(o.Json());
  EXPECT_FALSE(j["acknowledged"].get<bool>());
  EXPECT_TRUE(j["final_phase"].is_null());
  EXPECT_NE(j["failure_reason"].get<std::string>().find("no SERVO_STATUS"), std::string::npos);
}

TEST_F(TaskFollowerTest, CtrlCSendsCancelAndExits130) {
  controller_.script = {{servo_status_t::PHASE_APPROACH, ""}};
  int polls = 0;
  const task::TaskOutcome o = Run(5.0, [&] { return ++polls > 5; });
  EXPECT_EQ(o.ExitCode(), 130);
  EXPECT_EQ(nlohmann::json::parse(o.Json())["outcome"], "cancelled");
  while (lcm_->handleTimeout(0) > 0) {
  }
  EXPECT_GE(CountActions(task_request_t::ACTION_CANCEL), 1);
}

TEST_F(TaskFollowerTest, CancelLearnsTheRunningTaskAndWaitsForIdle) {
  task::TaskCanceller canceller(lcm_.get());
  controller_.Publish(12, servo_status_t::PHASE_LOOK);
  const task::CancelOutcome o = canceller.Run(1.0);
  EXPECT_EQ(o.kind, task::CancelOutcome::Kind::kCancelled) << o.Json();
  EXPECT_EQ(o.ExitCode(), 0);
  EXPECT_EQ(o.task_id, 12);
  EXPECT_EQ(nlohmann::json::parse(o.Json())["final_phase"], "IDLE");
  ASSERT_GE(CountActions(task_request_t::ACTION_CANCEL), 1);
  EXPECT_EQ(controller_.requests[0].task_id, 12);
}

TEST_F(TaskFollowerTest, CancelWithNothingRunningOrNoController) {
  {
    task::TaskCanceller canceller(lcm_.get());
    controller_.Publish(0, servo_status_t::PHASE_IDLE);
    const task::CancelOutcome o = canceller.Run(0.5);
    EXPECT_EQ(o.kind, task::CancelOutcome::Kind::kNothingToCancel);
    EXPECT_EQ(o.ExitCode(), 0);
  }
  task::TaskCanceller canceller(lcm_.get());
  const task::CancelOutcome o = canceller.Run(0.2);
  EXPECT_EQ(o.kind, task::CancelOutcome::Kind::kNoController);
  EXPECT_EQ(o.ExitCode(), 1);
  EXPECT_EQ(nlohmann::json::parse(o.Json())["outcome"], "no_controller");
  EXPECT_TRUE(controller_.requests.empty());
}

// The program itself, as a user runs it: `vsgrasp-task fetch` on a udpm bus of
// the test's own, against the scripted controller served on a thread here.
class TaskProgramTest : public ::testing::Test {
 protected:
  TaskProgramTest()
      : url_(test::PrivateUdpmUrl(42000)),
        lcm_(std::make_unique<lcm::LCM>(url_)),
        controller_(lcm_.get()) {}
  test::CommandResult Fetch(const std::string& args) {
    EXPECT_TRUE(lcm_->good());
    std::atomic<bool> done{false};
    std::thread serve([&] {
      while (!done) lcm_->handleTimeout(20);
    });
    setenv("LCM_DEFAULT_URL", url_.c_str(),
           1);  // the program's bus (common/runtime/runtime.h LcmUrl)
    const test::CommandResult r = RunTool("vsgrasp-task", "fetch " + args);
    unsetenv("LCM_DEFAULT_URL");
    done = true;
    serve.join();
    return r;
  }
  std::string url_;
  std::unique_ptr<lcm::LCM> lcm_;
  ScriptedController controller_;
};

TEST_F(TaskProgramTest, FetchPrintsTheOutcomeAsOneJsonLineAndExits0) {
  controller_.script = {{servo_status_t::PHASE_SEARCH, ""},
                        {servo_status_t::PHASE_GRASP, ""},
                        {servo_status_t::PHASE_DONE, ""}};
  const test::CommandResult r = Fetch("Cu1 --deliver 1,2,0.5 --timeout 10");
  EXPECT_EQ(r.exit_code, 0) << r.out << r.err;
  ASSERT_EQ(std::count(r.out.begin(), r.out.end(), '\n'), 1) << r.out;
  const auto j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j["outcome"], "success");
  EXPECT_EQ(j["final_phase"], "DONE");
  ASSERT_FALSE(controller_.requests.empty());
  const task_request_t& t = controller_.requests[0];
  EXPECT_EQ(t.action, task_request_t::ACTION_FETCH);
  EXPECT_EQ(j["task_id"], t.task_id);
  EXPECT_EQ(t.object_name, "Cu");
  EXPECT_EQ(t.object_serial, '1');
  EXPECT_DOUBLE_EQ(t.deliver_yaw_rad, 0.5);
}

TEST_F(TaskProgramTest, AFailedFetchExits1WithTheControllersReason) {
  controller_.script = {{servo_status_t::PHASE_SEARCH, ""},
                        {servo_status_t::PHASE_FAILED, "arm module 4 (theta6) error 7"}};
  const test::CommandResult r = Fetch("Cu1 --timeout 10");
  EXPECT_EQ(r.exit_code, 1) << r.out << r.err;
  const auto j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j["outcome"], "failure");
  EXPECT_EQ(j["failure_reason"], "controller FAILED: arm module 4 (theta6) error 7");
}

}  // namespace
}  // namespace vsgrasp
