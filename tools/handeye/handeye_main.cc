// vsgrasp-handeye: hand-eye calibration of the eye-in-hand camera (docs/method.md §3)
// from a JSON file of arm poses and camera target poses; every method side by
// side and the project's answer (see common/handeye_opencv/handeye_opencv.h).
//
// Exit codes: 0 success; 2 malformed input (unreadable file, bad JSON, a bad
// number or count, too few poses, parallel rotation axes); 3 internal error.

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <vector>

#include "common/handeye_opencv/handeye_opencv.h"
#include "common/io/cli.h"

namespace vsgrasp {
namespace {

constexpr const char* kTool = "vsgrasp-handeye";

constexpr const char* kUsage = R"(usage:
  vsgrasp-handeye FILE.json [--rotation-sigma-rad S] [--translation-sigma-cm S]
  vsgrasp-handeye - ...        (reads the JSON from standard input)
  vsgrasp-handeye --help

Input: {"poses": [{"base_T_ee": POSE, "cam_T_target": POSE}, ...]}, at least 3
poses, the arm rotating about at least two different axes. base_T_ee is the
end-effector pose in the base frame (forward kinematics); cam_T_target is the
target's pose in the camera frame (e.g. from a checkerboard). POSE is
{"rpy": [r, p, y], "p": [x, y, z]} or {"T": [[4 rows of 4]]}; cm and rad,
R = RotX(roll) RotY(pitch) RotZ(yaw) (docs/method.md §2).

Output: {"ee_T_cam": POSE, "method": NAME, "residual": RESIDUAL,
         "methods": {NAME: {"ee_T_cam": POSE, "residual": RESIDUAL}, ...}}
with POSE = {"T": ..., "rpy": ..., "p": ...} and RESIDUAL = {"rotation_rad": ..,
"translation_cm": ..}: the RMS over all pose pairs of the angle and the
translation by which A X B misses X (A = EjT_Ei, B = ciT_cj). NAME is one of
kronecker (docs/method.md §3), tsai, park, horaud, andreff, daniilidis (OpenCV) and
refined (maximum likelihood over every pose, started from the best linear
answer). The answer is "refined" unless the refinement failed; a method that
failed is listed as {"error": MESSAGE}.

--rotation-sigma-rad, --translation-sigma-cm: the expected noise of the camera
poses (defaults 0.002 rad, 0.5 cm); they weight the refinement.
Exit codes: 0 ok, 2 malformed input.
)";

std::string ReadInput(const std::string& path) {
  std::ostringstream text;
  if (path == "-") {
    text << std::cin.rdbuf();
    if (std::cin.bad()) throw cli::CliError("cannot read standard input");
    return text.str();
  }
  std::error_code ec;
  if (std::filesystem::is_directory(path, ec)) {
    throw cli::CliError("cannot read '" + path + "': it is a directory");
  }
  std::ifstream file(path, std::ios::binary);
  if (!file) throw cli::CliError("cannot open '" + path + "': " + std::strerror(errno));
  text << file.rdbuf();
  if (file.bad()) throw cli::CliError("cannot read '" + path + "'");
  return text.str();
}

// Strict reading: unknown keys are errors, so a typo ("base_T_EE") does not
// silently drop data.
std::vector<HandEyePose> PosesFromJson(const nlohmann::json& input) {
  if (!input.is_object()) throw cli::CliError("input: expected an object {\"poses\": [...]}");
  for (const auto& item : input.items()) {
    if (item.key() != "poses") throw cli::CliError("input: unknown key '" + item.key() + "'");
  }
  if (!input.contains("poses")) throw cli::CliError("input: missing key 'poses'");
  const nlohmann::json& list = input["poses"];
  if (!list.is_array()) throw cli::CliError("poses: expected an array");
  std::vector<HandEyePose> poses;
  for (size_t i = 0; i < list.size(); ++i) {
    const std::string what = "poses[" + std::to_string(i) + "]";
    const nlohmann::json& entry = list[i];
    if (!entry.is_object()) throw cli::CliError(what + ": expected an object");
    for (const auto& item : entry.items()) {
      if (item.key() != "base_T_ee" && item.key() != "cam_T_target") {
        throw cli::CliError(what + ": unknown key '" + item.key() + "'");
      }
    }
    if (!entry.contains("base_T_ee") || !entry.contains("cam_T_target")) {
      throw cli::CliError(what + ": needs both 'base_T_ee' and 'cam_T_target'");
    }
    HandEyePose pose;
    pose.base_T_ee = cli::TransformFromJson(entry["base_T_ee"], what + ".base_T_ee");
    pose.cam_T_target = cli::TransformFromJson(entry["cam_T_target"], what + ".cam_T_target");
    poses.push_back(pose);
  }
  return poses;
}

nlohmann::json ResidualToJson(const HandEyeResidual& residual) {
  return {{"rotation_rad", residual.rotation_rad}, {"translation_cm", residual.translation_cm}};
}

int Main(int argc, char** argv) {
  std::string path;
  bool have_path = false;
  HandEyeOptions options;
  for (int i = 1; i < argc; ++i) {
    const std::string arg = argv[i];
    if (arg == "--help" || arg == "-h") {
      std::fputs(kUsage, stdout);
      return 0;
    }
    if (arg == "--rotation-sigma-rad" || arg == "--translation-sigma-cm") {
      if (i + 1 >= argc) throw cli::CliError(arg + ": missing value");
      const double value = cli::ParseFiniteDouble(argv[++i], arg);
      if (value <= 0.0) throw cli::CliError(arg + ": must be positive");
      (arg == "--rotation-sigma-rad" ? options.camera_rotation_sigma_rad
                                     : options.camera_translation_sigma_cm) = value;
      continue;
    }
    if (arg.size() > 1 && arg[0] == '-') throw cli::CliError("unknown option '" + arg + "'");
    if (have_path) throw cli::CliError("expected one input file, got more (see --help)");
    path = arg;
    have_path = true;
  }
  if (!have_path) throw cli::CliError("expected an input file or '-' (see --help)");

  const std::vector<HandEyePose> poses = PosesFromJson(nlohmann::json::parse(ReadInput(path)));
  const HandEyeResult result = CalibrateHandEye(poses, options);

  nlohmann::json methods = nlohmann::json::object();
  for (const HandEyeSolution& s : result.solutions) {
    methods[HandEyeMethodName(s.method)] =
        s.ok ? nlohmann::json{{"ee_T_cam", cli::TransformToJson(s.ee_T_cam)},
                              {"residual", ResidualToJson(s.residual)}}
             : nlohmann::json{{"error", s.error}};
  }
  const nlohmann::json output = {{"ee_T_cam", cli::TransformToJson(result.ee_T_cam)},
                                 {"method", HandEyeMethodName(result.method)},
                                 {"residual", ResidualToJson(result.residual)},
                                 {"methods", methods}};
  std::printf("%s\n", output.dump().c_str());  // one line, like vsgrasp-kin
  return 0;
}

}  // namespace
}  // namespace vsgrasp

int main(int argc, char** argv) {
  return vsgrasp::cli::RunCli(vsgrasp::kTool, vsgrasp::Main, argc, argv);
}
