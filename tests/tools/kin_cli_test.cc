// Runs the vsgrasp-kin binary and checks its JSON against the library.

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <nlohmann/json.hpp>
#include <set>
#include <string>

#include "common/math/kinematics.h"
#include "tests/tools/run_command.h"

namespace vsgrasp {
namespace {

using nlohmann::json;
using test::CommandResult;
using test::RunTool;

// Arguments printed exactly (round-trip precision), so the tool sees the same
// doubles as the library call in the test.
std::string Args(const JointVector& v) {
  std::string out;
  char buffer[64];
  for (int i = 0; i < 6; ++i) {
    std::snprintf(buffer, sizeof(buffer), " %.17g", v[i]);
    out += buffer;
  }
  return out;
}

std::set<std::string> Keys(const json& j) {
  std::set<std::string> keys;
  for (auto it = j.begin(); it != j.end(); ++it) keys.insert(it.key());
  return keys;
}

json ParseOutput(const CommandResult& r) {
  json j;
  EXPECT_NO_THROW(j = json::parse(r.out)) << "stdout: " << r.out;
  return j;
}

int CountLines(const std::string& text) {
  int lines = 0;
  for (char c : text) lines += c == '\n' ? 1 : 0;
  return lines;
}

JointVector SampleQ() {
  JointVector q;
  q << 0.3, 40.0, -0.4, 0.7, 1.1, -0.6;
  return q;
}

TEST(KinCliTest, FkPrintsPoseJsonMatchingTheLibrary) {
  JointVector q;
  q << -0.5, 33.25, 1.2, -2.1, 0.4, 2.9;  // negative numbers are values, not options
  const CommandResult r = RunTool("vsgrasp-kin", "fk" + Args(q));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const json j = ParseOutput(r);
  EXPECT_EQ(Keys(j), (std::set<std::string>{"T", "rpy", "p"}));
  const Transform T = ForwardKinematics(q);
  ASSERT_EQ(j["T"].size(), 4u);
  for (int i = 0; i < 4; ++i) {
    ASSERT_EQ(j["T"][i].size(), 4u);
    for (int k = 0; k < 4; ++k) EXPECT_EQ(j["T"][i][k].get<double>(), T.matrix()(i, k));
  }
  const Eigen::Vector3d rpy = RpyFromRotation(T.linear());
  for (int i = 0; i < 3; ++i) {
    EXPECT_EQ(j["rpy"][i].get<double>(), rpy[i]);
    EXPECT_EQ(j["p"][i].get<double>(), T.translation()[i]);
  }
}

TEST(KinCliTest, JacPrintsTheSixBySixJacobian) {
  const JointVector q = SampleQ();
  const CommandResult r = RunTool("vsgrasp-kin", "jac" + Args(q));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const json j = ParseOutput(r);
  EXPECT_EQ(Keys(j), (std::set<std::string>{"J"}));
  const Jacobian J = EndEffectorJacobian(q);
  ASSERT_EQ(j["J"].size(), 6u);
  for (int i = 0; i < 6; ++i) {
    ASSERT_EQ(j["J"][i].size(), 6u);
    for (int k = 0; k < 6; ++k) EXPECT_EQ(j["J"][i][k].get<double>(), J(i, k));
  }
}

// The pose of q as the tool's "ik" arguments (roll pitch yaw px py pz).
JointVector PoseArgs(const JointVector& q, Transform* base_T_ee) {
  const Transform T = ForwardKinematics(q);
  const Eigen::Vector3d rpy = RpyFromRotation(T.linear());
  JointVector args;
  args << rpy, T.translation();
  *base_T_ee = TransformFromRpyP(rpy, T.translation());
  return args;
}

TEST(KinCliTest, IkPrintsEverySolutionValidityAndBestMatchingTheLibrary) {
  Transform T;
  const JointVector pose = PoseArgs(SampleQ(), &T);
  const CommandResult r = RunTool("vsgrasp-kin", "ik" + Args(pose));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const json j = ParseOutput(r);
  EXPECT_EQ(Keys(j), (std::set<std::string>{"solutions", "valid", "best"}));

  const IkSolutions ik = InverseKinematics(T);
  ASSERT_EQ(ik.count, 4);
  ASSERT_EQ(j["solutions"].size(), 4u);
  ASSERT_EQ(j["valid"].size(), 4u);
  bool found_sample = false;
  for (int i = 0; i < ik.count; ++i) {
    JointVector q;
    ASSERT_EQ(j["solutions"][i].size(), 6u);
    for (int k = 0; k < 6; ++k) {
      q[k] = j["solutions"][i][k].get<double>();
      EXPECT_EQ(q[k], ik.solutions[i].q[k]);
    }
    EXPECT_EQ(j["valid"][i].get<bool>(), ik.solutions[i].within_limits);
    const Transform back = ForwardKinematics(q);
    EXPECT_LT(RotationAngleBetween(back.linear(), T.linear()), 1e-9);
    EXPECT_LT((back.translation() - T.translation()).norm(), 1e-9);
    if ((q - SampleQ()).norm() < 1e-9) found_sample = true;
  }
  EXPECT_TRUE(found_sample);
  // best: the selector from q = 0.
  ASSERT_TRUE(j["best"].is_number_integer());
  EXPECT_EQ(j["best"].get<int>(), SelectSolution(ik, JointVector::Zero()));
}

TEST(KinCliTest, IkFromPicksTheSolutionNearestTheGivenQ) {
  Transform T;
  const JointVector pose = PoseArgs(SampleQ(), &T);
  const IkSolutions ik = InverseKinematics(T);
  ASSERT_EQ(ik.count, 4);
  for (int target = 0; target < ik.count; ++target) {
    JointVector from = ik.solutions[target].q;
    from[4] += 0.01;  // near, not equal
    const CommandResult r = RunTool("vsgrasp-kin", "ik" + Args(pose) + " --from" + Args(from));
    ASSERT_EQ(r.exit_code, 0) << r.err;
    const json j = ParseOutput(r);
    EXPECT_EQ(j["best"].get<int>(), target);
  }
}

TEST(KinCliTest, IkLimitsMarkValidityAndNoValidSolutionExitsOne) {
  Transform T;
  const JointVector pose = PoseArgs(SampleQ(), &T);
  JointVector lower, upper;
  lower << -M_PI, 0.0, -M_PI, 0.0, -M_PI, -M_PI;
  upper << M_PI, 1e9, M_PI, 1.5, M_PI, M_PI;
  CommandResult r = RunTool(
      "vsgrasp-kin", "ik" + Args(pose) + " --lower" + Args(lower) + " --upper" + Args(upper));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  json j = ParseOutput(r);
  JointLimits limits;
  limits.lower = lower;
  limits.upper = upper;
  const IkSolutions ik = InverseKinematics(T, limits);
  ASSERT_EQ(j["valid"].size(), static_cast<size_t>(ik.count));
  int valid = 0;
  for (int i = 0; i < ik.count; ++i) {
    EXPECT_EQ(j["valid"][i].get<bool>(), ik.solutions[i].within_limits);
    valid += j["valid"][i].get<bool>() ? 1 : 0;
  }
  EXPECT_EQ(valid, 2);
  EXPECT_TRUE(ik.solutions[j["best"].get<int>()].within_limits);

  // d2 capped at 1 cm: every solution listed, none valid, best null, exit 1.
  upper[1] = 1.0;
  r = RunTool("vsgrasp-kin", "ik" + Args(pose) + " --upper" + Args(upper));
  EXPECT_EQ(r.exit_code, 1);
  j = ParseOutput(r);
  EXPECT_EQ(j["solutions"].size(), 4u);
  for (const json& v : j["valid"]) EXPECT_FALSE(v.get<bool>());
  EXPECT_TRUE(j["best"].is_null());
  EXPECT_NE(r.err.find("joint ranges"), std::string::npos) << r.err;
}

TEST(KinCliTest, UnreachablePoseExitsOneWithEmptyResultAndReason) {
  for (const char* args : {"ik 0 0 0 10 20 200", "ik 0 0 0 10 20 -100"}) {
    const CommandResult r = RunTool("vsgrasp-kin", args);
    EXPECT_EQ(r.exit_code, 1) << args;
    const json j = ParseOutput(r);
    EXPECT_EQ(j, json::parse(R"({"solutions": [], "valid": [], "best": null})"));
    EXPECT_NE(r.err.find("unreachable"), std::string::npos) << r.err;
    EXPECT_EQ(CountLines(r.err), 1) << r.err;
  }
}

TEST(KinCliTest, MalformedInputExitsTwoWithOneLineMessage) {
  const char* cases[] = {
      "",                                                         // no subcommand
      "bogus 1 2 3 4 5 6",                                        // unknown subcommand
      "fk 1 2 3 4 5",                                             // too few
      "fk 1 2 3 4 5 6 7",                                         // too many
      "jac 1 2 3 x 5 6",                                          // not a number
      "jac 1 2 3 4 5 6abc",                                       // trailing characters
      "fk 1 2 3 nan 5 6",                                         // NaN
      "ik 1 2 3 4 5 inf",                                         // infinity
      "ik 1 2 3 4 5 -inf",                                        // infinity
      "ik 0 0 0 0 0 60 1e999",                                    // overflow, and too many
      "fk 1 2 3 4 5 1e999",                                       // overflow
      "ik 0 0 0 0 0 60 --from 1 2 3",                             // short option vector
      "ik 0 0 0 0 0 60 --bogus",                                  // unknown option
      "fk 1 2 3 4 5 6 --from 1 2 3 4 5 6",                        // option of another subcommand
      "ik 0 0 0 0 0 60 --lower 0 0 0 0 0 0 --upper 0 0 0 0 0 0",  // empty range
      "ik '' 0 0 0 0 60",                                         // empty argument
  };
  for (const char* args : cases) {
    const CommandResult r = RunTool("vsgrasp-kin", args);
    EXPECT_EQ(r.exit_code, 2) << "args: " << args << "\nstderr: " << r.err;
    EXPECT_EQ(CountLines(r.err), 1) << "args: " << args << "\nstderr: " << r.err;
    EXPECT_NE(r.err.find("vsgrasp-kin: error:"), std::string::npos) << r.err;
    EXPECT_TRUE(r.out.empty()) << "args: " << args << "\nstdout: " << r.out;
  }
}

TEST(KinCliTest, HelpPrintsUsage) {
  for (const char* args : {"--help", "ik --help", "-h"}) {
    const CommandResult r = RunTool("vsgrasp-kin", args);
    EXPECT_EQ(r.exit_code, 0);
    EXPECT_NE(r.out.find("usage:"), std::string::npos);
    EXPECT_NE(r.out.find("vsgrasp-kin ik ROLL PITCH YAW PX PY PZ"), std::string::npos);
  }
}

}  // namespace
}  // namespace vsgrasp
