// vsgrasp-kin: forward kinematics, analytical inverse kinematics and the
// end-effector Jacobian of docs/method.md §2's generalized manipulator, as JSON.
//
// Exit codes: 0 success; 1 the pose has no usable IK solution (unreachable, or
// no solution within the joint ranges); 2 malformed input; 3 internal error.

#include <cstdio>
#include <cstring>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "common/io/cli.h"
#include "common/math/kinematics.h"

namespace vsgrasp {
namespace {

constexpr const char* kTool = "vsgrasp-kin";

constexpr const char* kUsage = R"(usage:
  vsgrasp-kin fk T1 D2 T3 T4 T5 T6
      0T_E of q as {"T": [[4 rows of 4]], "rpy": [r, p, y], "p": [x, y, z]}.
  vsgrasp-kin ik ROLL PITCH YAW PX PY PZ [--from Q1 .. Q6] [--lower Q1 .. Q6]
                                         [--upper Q1 .. Q6]
      Every closed-form IK solution (up to four, before joint-range filtering)
      as {"solutions": [[T1, D2, T3, T4, T5, T6], ...], "valid": [bool, ...],
      "best": index or null}. valid: the solution lies in the joint ranges
      (lower, upper], by default docs/method.md's: d2 > 0, revolute joints in (-pi, pi].
      best: the valid solution with the shortest path from --from (default
      q = 0): sum of squared joint differences, angles wrapped, a cm of d2
      weighted as 1/28.5 rad. --from also gives the free angle at singular poses.
      An unreachable pose prints {"solutions": [], "valid": [], "best": null}
      and exits 1 with the reason on stderr; so does a pose whose solutions all
      lie outside the joint ranges (with the solutions listed).
  vsgrasp-kin jac T1 D2 T3 T4 T5 T6
      E_J(q), the 6x6 Jacobian in the end-effector frame: {"J": [[6 rows of 6]]};
      rows vx vy vz (cm/s) wx wy wz (rad/s), columns qdot.
  vsgrasp-kin --help

Units: cm and rad. Orientation: R = RotX(roll) RotY(pitch) RotZ(yaw) about the
moving axes (docs/method.md §2). q = (theta1, d2, theta3, theta4, theta5, theta6).
Exit codes: 0 ok, 1 no usable IK solution, 2 malformed input.
)";

// Parsed command line: the subcommand, its positional numbers and options.
struct Arguments {
  std::string command;
  std::vector<double> numbers;
  JointVector from = JointVector::Zero();
  JointLimits limits;
};

JointVector ParseJointVector(char** argv, int argc, int* i, const std::string& option) {
  JointVector q;
  for (int j = 0; j < 6; ++j) {
    if (*i + 1 >= argc) {
      throw cli::CliError(option + " needs 6 numbers (theta1 d2 theta3 theta4 theta5 theta6)");
    }
    ++*i;
    q[j] = cli::ParseFiniteDouble(argv[*i], option + " value " + std::to_string(j + 1));
  }
  return q;
}

Arguments ParseArguments(int argc, char** argv) {
  Arguments args;
  if (argc < 2) throw cli::CliError("missing subcommand (fk, ik or jac); see --help");
  args.command = argv[1];
  if (args.command != "fk" && args.command != "ik" && args.command != "jac") {
    throw cli::CliError("unknown subcommand '" + args.command + "' (expected fk, ik or jac)");
  }
  for (int i = 2; i < argc; ++i) {
    const std::string arg = argv[i];
    if (arg.rfind("--", 0) == 0) {
      if (args.command != "ik") {
        throw cli::CliError("unknown option '" + arg + "' for " + args.command);
      }
      if (arg == "--from") {
        args.from = ParseJointVector(argv, argc, &i, arg);
      } else if (arg == "--lower") {
        args.limits.lower = ParseJointVector(argv, argc, &i, arg);
      } else if (arg == "--upper") {
        args.limits.upper = ParseJointVector(argv, argc, &i, arg);
      } else {
        throw cli::CliError("unknown option '" + arg + "'");
      }
      continue;
    }
    const int position = static_cast<int>(args.numbers.size()) + 1;
    args.numbers.push_back(
        cli::ParseFiniteDouble(arg, args.command + " argument " + std::to_string(position)));
  }
  if (args.numbers.size() != 6) {
    throw cli::CliError(args.command + " takes 6 numbers, got " +
                        std::to_string(args.numbers.size()) + "; see --help");
  }
  for (int j = 0; j < 6; ++j) {
    if (!(args.limits.lower[j] < args.limits.upper[j])) {
      throw cli::CliError("joint " + std::to_string(j + 1) + ": lower limit must be below upper");
    }
  }
  return args;
}

JointVector ToJointVector(const std::vector<double>& v) {
  JointVector q;
  for (int j = 0; j < 6; ++j) q[j] = v[j];
  return q;
}

nlohmann::json MatrixToJson(const Jacobian& J) {
  nlohmann::json rows = nlohmann::json::array();
  for (int i = 0; i < 6; ++i) {
    nlohmann::json row = nlohmann::json::array();
    for (int j = 0; j < 6; ++j) row.push_back(J(i, j));
    rows.push_back(row);
  }
  return rows;
}

void Print(const nlohmann::json& value) { std::printf("%s\n", value.dump().c_str()); }

int RunIk(const Arguments& args) {
  const Transform base_T_ee =
      TransformFromRpyP(Eigen::Vector3d(args.numbers[0], args.numbers[1], args.numbers[2]),
                        Eigen::Vector3d(args.numbers[3], args.numbers[4], args.numbers[5]));
  const IkSolutions ik = InverseKinematics(base_T_ee, args.limits, args.from);
  nlohmann::json solutions = nlohmann::json::array();
  nlohmann::json valid = nlohmann::json::array();
  for (int i = 0; i < ik.count; ++i) {
    const IkSolution& s = ik.solutions[i];
    solutions.push_back({s.q[0], s.q[1], s.q[2], s.q[3], s.q[4], s.q[5]});
    valid.push_back(s.within_limits);
    if (s.status != IkSolutionStatus::kOk) {
      std::fprintf(stderr, "%s: note: solution %d: %s\n", kTool, i, ToString(s.status));
    }
  }
  const int best = SelectSolution(ik, args.from);
  Print({{"solutions", solutions},
         {"valid", valid},
         {"best", best >= 0 ? nlohmann::json(best) : nlohmann::json(nullptr)}});
  if (ik.status != IkStatus::kOk) {
    std::fprintf(stderr, "%s: %s\n", kTool, ToString(ik.status));
    return 1;
  }
  if (best < 0) {
    std::fprintf(stderr, "%s: no IK solution lies within the joint ranges\n", kTool);
    return 1;
  }
  return 0;
}

int Main(int argc, char** argv) {
  for (int i = 1; i < argc; ++i) {
    if (std::strcmp(argv[i], "--help") == 0 || std::strcmp(argv[i], "-h") == 0) {
      std::fputs(kUsage, stdout);
      return 0;
    }
  }
  const Arguments args = ParseArguments(argc, argv);
  if (args.command == "fk") {
    Print(cli::TransformToJson(ForwardKinematics(ToJointVector(args.numbers))));
    return 0;
  }
  if (args.command == "jac") {
    Print({{"J", MatrixToJson(EndEffectorJacobian(ToJointVector(args.numbers)))}});
    return 0;
  }
  return RunIk(args);
}

}  // namespace
}  // namespace vsgrasp

int main(int argc, char** argv) {
  return vsgrasp::cli::RunCli(vsgrasp::kTool, vsgrasp::Main, argc, argv);
}
