// vsgrasp-calibrate-handeye: active calibration of the eye-in-hand camera.
// With the base still, drives the arm (ARM_COMMAND position ramps, so the same
// on the simulator and the real robot) through known configurations, waits for
// each move to settle (ARM_STATUS), takes a CAMERA_IMAGE of the checkerboard at
// each, fits intrinsics (Zhang) and ee_T_cam (docs/method.md §3, every method), and
// writes the camera file (--camera of every tool) and the hand-eye file
// (--handeye of the controller) only when the result passes its checks.
// See tools/calibrate_handeye/README.md.
//
//   vsgrasp-calibrate-handeye [--camera-out FILE] [--handeye-out FILE]
//       [--movements FILE] [--board COLSxROWS] [--square-mm MM]
//       [--distortion none|radial2|radial2-tangential|radial3-tangential]
//       [--speed RAD_S] [--accel RAD_S2] [--settle-s S] [--move-timeout-s S]
//       [--lost-timeout-s S] [--startup-timeout-s S] [--sim-clock]
//       [--sync-name NAME] [--ground-truth]
//       [--save-images DIR] [--from-views DIR] [--max-rotation-residual-deg D]
//       [--max-translation-residual-mm MM] [--max-rotation-std-deg D]
//       [--max-translation-std-mm MM]
//
// Exit codes: 0 files written; 2 bad arguments or movement file; 3 the arm or
// simulator failed (lost, a module in error, a move that did not finish,
// interrupted): the arm is halted; 4 the calibration was refused (poor
// residuals or views): nothing written, the problems and the movements to add
// are printed.

#include <sys/stat.h>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <memory>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <optional>
#include <string>
#include <vector>

#include "common/io/camera_file.h"
#include "common/io/cli.h"
#include "common/io/image_message.h"
#include "common/runtime/pose.h"
#include "common/runtime/runtime.h"
#include "lcmtypes/channels.h"
#include "tools/calibrate_handeye/calibrate_handeye.h"
#include "vsgrasp_lcm/arm_command_t.hpp"
#include "vsgrasp_lcm/arm_status_t.hpp"
#include "vsgrasp_lcm/ground_truth_t.hpp"
#include "vsgrasp_lcm/image_t.hpp"

namespace vsgrasp::handeye_cal {
namespace {

constexpr const char* kTool = "vsgrasp-calibrate-handeye";
using cli::CliError;
using vsgrasp_lcm::arm_module_command_t;
using vsgrasp_lcm::arm_module_status_t;

constexpr const char* kUsage = R"(usage: vsgrasp-calibrate-handeye [options]
Put the base still with the calibration board (4 x 4 squares of 22 mm on a white
card) about 25 cm in front of the camera, facing it, then run this. The arm visits
each configuration (default: 24 offsets from where it starts), the camera images
the board at each, and the camera and hand-eye files are written if the result
passes its checks; otherwise it says what to add. The arm returns to its start.

  --camera-out FILE      intrinsics, OpenCV YAML (default camera.yaml)
  --handeye-out FILE     ee_T_cam, JSON as vsgrasp-handeye prints (default handeye.json)
  --movements FILE       {"relative": true, "configurations": [[j1,t4,t5,t6], ...]} (rad)
  --board COLSxROWS      inner corners (default 3x3: 4 x 4 squares)
  --square-mm MM         square side (default 22)
  --distortion MODEL     none | radial2 | radial2-tangential (default) | radial3-tangential
  --speed RAD_S          ramp velocity (default 1.0)    --accel RAD_S2   (default 2.0)
  --settle-s S           the arm still this long before an image (default 0.2)
  --move-timeout-s S     a move must settle within this (default 20, protocol time)
  --lost-timeout-s S     no ARM_STATUS (or SIM_CLOCK) this long: lost (default 2, wall)
  --startup-timeout-s S  wait this long for the first ARM_STATUS (default 30, wall)
  --sim-clock            run on SIM_CLOCK (vsgrasp-sim --fast --sync NAME)
  --sync-name NAME       the name acknowledged on SIM_CLOCK_ACK (default CALIBRATE)
  --ground-truth         simulation only: compare with SIM_GROUND_TRUTH's camera pose
  --save-images DIR      write each view as DIR/view_NN.png and the joints in DIR/views.json
  --from-views DIR       calibrate from a saved DIR (no robot): try other settings offline
  --max-rotation-residual-deg D, --max-translation-residual-mm MM,
  --max-rotation-std-deg D, --max-translation-std-mm MM   acceptance limits
Prints one JSON line on stdout (the result); progress on stderr.
Exit: 0 written, 2 bad input, 3 arm/simulator failure (arm halted), 4 refused.
)";

struct Options {
  std::string camera_out = "camera.yaml";
  std::string handeye_out = "handeye.json";
  std::string movements_file;
  std::string save_images, from_views;
  std::string sync_name = "CALIBRATE";
  Settings settings;
  double speed = 1.0, accel = 2.0, settle_s = 0.2, move_timeout_s = 20, lost_timeout_s = 2,
         startup_timeout_s = 30;
  bool sim_clock = false, ground_truth = false;
};

double Positive(const std::string& text, const std::string& what) {
  const double v = cli::ParseFiniteDouble(text, what);
  if (!(v > 0)) throw CliError(what + " must be > 0");
  return v;
}

Options ParseOptions(int argc, char** argv) {
  Options o;
  for (cli::ArgReader args(argc, argv); args.Next();) {
    const std::string& a = args.arg();
    if (a == "--help" || a == "-h") {
      std::fputs(kUsage, stdout);
      std::exit(0);
    } else if (a == "--camera-out") {
      o.camera_out = args.Value();
    } else if (a == "--handeye-out") {
      o.handeye_out = args.Value();
    } else if (a == "--movements") {
      o.movements_file = args.Value();
    } else if (a == "--save-images") {
      o.save_images = args.Value();
    } else if (a == "--from-views") {
      o.from_views = args.Value();
    } else if (a == "--sync-name") {
      o.sync_name = args.Value();
    } else if (a == "--board") {
      const std::string v = args.Value();
      int cols = 0, rows = 0;
      char x = 0, extra = 0;
      if (std::sscanf(v.c_str(), "%d%c%d%c", &cols, &x, &rows, &extra) != 3 || x != 'x' ||
          cols < 2 || rows < 2 || cols > 50 || rows > 50) {
        throw CliError("--board: expected COLSxROWS inner corners, e.g. 3x3 (2..50 each), got '" +
                       v + "'");
      }
      o.settings.board.cols = cols;
      o.settings.board.rows = rows;
    } else if (a == "--square-mm") {
      o.settings.board.square_mm = Positive(args.Value(), a);
    } else if (a == "--distortion") {
      const std::string v = args.Value();
      if (v == "none")
        o.settings.intrinsics.distortion = DistortionModel::kNone;
      else if (v == "radial2")
        o.settings.intrinsics.distortion = DistortionModel::kRadial2;
      else if (v == "radial2-tangential")
        o.settings.intrinsics.distortion = DistortionModel::kRadial2Tangential;
      else if (v == "radial3-tangential")
        o.settings.intrinsics.distortion = DistortionModel::kRadial3Tangential;
      else
        throw CliError(
            "--distortion: expected none, radial2, radial2-tangential or radial3-tangential, got "
            "'" +
            v + "'");
    } else if (a == "--speed") {
      o.speed = Positive(args.Value(), a);
    } else if (a == "--accel") {
      o.accel = Positive(args.Value(), a);
    } else if (a == "--settle-s") {
      o.settle_s = Positive(args.Value(), a);
    } else if (a == "--move-timeout-s") {
      o.move_timeout_s = Positive(args.Value(), a);
    } else if (a == "--lost-timeout-s") {
      o.lost_timeout_s = Positive(args.Value(), a);
    } else if (a == "--startup-timeout-s") {
      o.startup_timeout_s = Positive(args.Value(), a);
    } else if (a == "--sim-clock") {
      o.sim_clock = true;
    } else if (a == "--ground-truth") {
      o.ground_truth = true;
    } else if (a == "--max-rotation-residual-deg") {
      o.settings.max_rotation_residual_rad = Positive(args.Value(), a) * M_PI / 180;
    } else if (a == "--max-translation-residual-mm") {
      o.settings.max_translation_residual_cm = Positive(args.Value(), a) / 10;
    } else if (a == "--max-rotation-std-deg") {
      o.settings.max_rotation_std_rad = Positive(args.Value(), a) * M_PI / 180;
    } else if (a == "--max-translation-std-mm") {
      o.settings.max_translation_std_cm = Positive(args.Value(), a) / 10;
    } else {
      throw CliError("unknown argument '" + a + "' (see --help)");
    }
  }
  return o;
}

MovementSet ReadMovements(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw CliError("--movements: cannot read '" + path + "'");
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(in);
  } catch (const nlohmann::json::exception& e) {
    throw CliError("--movements '" + path + "' is not valid JSON: " + e.what());
  }
  return MovementsFromJson(j);
}

// A failure of the robot side: exit 3 after halting the arm.
class RobotError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// The LCM side: latest arm status, images on request, ground truth.
class Session {
 public:
  Session(lcm::LCM* lcm, const Options& o)
      : lcm_(lcm), o_(o), clock_(lcm, o.sim_clock, o.sync_name) {
    lcm_->subscribe(channels::kArmStatus, &Session::OnStatus, this);
    lcm_->subscribe(channels::kCameraImage, &Session::OnImage, this);
    if (o.ground_truth) lcm_->subscribe(channels::kSimGroundTruth, &Session::OnTruth, this);
    last_alive_wall_ = runtime::WallUtime();
  }

  // Handles messages until the protocol time advances (a new SIM_CLOCK tick) or,
  // on the wall clock, for up to 10 ms. Throws RobotError when the other side is lost.
  void Spin() {
    if (o_.sim_clock) clock_.Acknowledge();  // the previous tick is done
    const int64_t tick = clock_.tick();
    const int64_t start = runtime::WallUtime();
    while (true) {
      if (runtime::StopRequested()) throw RobotError("interrupted (SIGINT/SIGTERM)");
      const int n = lcm_->handleTimeout(10);
      if (n < 0) throw RobotError("LCM error");
      const int64_t now_wall = runtime::WallUtime();
      if (o_.sim_clock && clock_.tick() != tick) {
        last_alive_wall_ = now_wall;
        return;
      }
      const bool running = o_.sim_clock ? clock_.tick() >= 1 : have_status_;
      const double limit_s = running ? o_.lost_timeout_s : o_.startup_timeout_s;
      if ((now_wall - last_alive_wall_) * 1e-6 > limit_s) {
        throw RobotError(
            std::string("lost the ") +
            (o_.sim_clock ? "simulator: no SIM_CLOCK tick" : "arm driver: no ARM_STATUS") +
            " for " + Format(limit_s) + " s");
      }
      if (!o_.sim_clock && (n == 0 || now_wall - start > 10000)) return;
    }
  }

  int64_t Now() const { return o_.sim_clock ? clock_.NowUtime() : runtime::WallUtime(); }
  bool have_status() const { return have_status_; }
  const vsgrasp_lcm::arm_status_t& status() const { return status_; }

  void RequestImage(int64_t after_utime) {
    image_after_ = after_utime;
    image_ready_ = false;
  }
  bool image_ready() const { return image_ready_; }
  const cv::Mat& image() const { return image_; }
  int64_t image_utime() const { return image_utime_; }
  const std::optional<Transform>& truth_ee_T_cam() const { return truth_; }

  void Publish(const vsgrasp_lcm::arm_command_t& msg) {
    lcm_->publish(channels::kArmCommand, &msg);
  }
  void Acknowledge() { clock_.Acknowledge(); }

  static std::string Format(double v) {
    char b[32];
    std::snprintf(b, sizeof(b), "%.1f", v);
    return b;
  }

 private:
  void OnStatus(const lcm::ReceiveBuffer*, const std::string&,
                const vsgrasp_lcm::arm_status_t* msg) {
    status_ = *msg;
    have_status_ = true;
    last_status_wall_ = runtime::WallUtime();
    if (!o_.sim_clock) last_alive_wall_ = last_status_wall_;
  }
  void OnImage(const lcm::ReceiveBuffer*, const std::string&, const vsgrasp_lcm::image_t* msg) {
    if (image_after_ < 0 || image_ready_ || msg->utime < image_after_) return;
    std::string error;
    cv::Mat bgr;
    if (!FromImageMessage(*msg, &bgr, &error)) {
      std::fprintf(stderr, "%s: warning: malformed image skipped: %s\n", kTool, error.c_str());
      return;
    }
    image_ = bgr.clone();
    image_utime_ = msg->utime;
    image_ready_ = true;
  }
  void OnTruth(const lcm::ReceiveBuffer*, const std::string&,
               const vsgrasp_lcm::ground_truth_t* msg) {
    truth_ = runtime::TransformFromPose(msg->world_T_ee, 100.0).inverse() *
             runtime::TransformFromPose(msg->world_T_camera, 100.0);
    const Transform base = runtime::TransformFromPose(msg->world_T_base, 100.0);
    if (!base0_) base0_ = base;
    base_drift_cm_ = std::max(base_drift_cm_, (base.translation() - base0_->translation()).norm());
  }

  lcm::LCM* lcm_;
  const Options& o_;
  runtime::Clock clock_;
  vsgrasp_lcm::arm_status_t status_{};
  bool have_status_ = false;
  int64_t last_status_wall_ = 0, last_alive_wall_ = 0;
  int64_t image_after_ = -1;
  bool image_ready_ = false;
  cv::Mat image_;
  int64_t image_utime_ = 0;
  std::optional<Transform> truth_;
  std::optional<Transform> base0_;
  double base_drift_cm_ = 0;

 public:
  double base_drift_cm() const { return base_drift_cm_; }
};

// Module states, by id 1..4 from the latest status. Throws RobotError for a module
// missing, in error or not homed.
struct ArmState {
  ArmJoints position{}, velocity{};
  std::array<int32_t, 4> state{};
};

ArmState ReadArm(const vsgrasp_lcm::arm_status_t& s) {
  ArmState a;
  std::array<bool, 4> seen{};
  for (int m = 0; m < s.num_modules && m < static_cast<int>(s.modules.size()); ++m) {
    const arm_module_status_t& ms = s.modules[m];
    const int k = ms.module_id - 1;
    if (k < 0 || k > 3) continue;
    if (!std::isfinite(ms.position_rad) || !std::isfinite(ms.velocity_rad_s)) {
      throw RobotError("ARM_STATUS: module " + std::to_string(ms.module_id) +
                       " reports a non-finite position");
    }
    seen[k] = true;
    a.position[k] = ms.position_rad;
    a.velocity[k] = ms.velocity_rad_s;
    a.state[k] = ms.state;
    if (ms.state & arm_module_status_t::STATE_ERROR) {
      throw RobotError("module " + std::to_string(ms.module_id) + " is in error (error code " +
                       std::to_string(ms.error_code) +
                       "): reset it (MODE_RESET) and check its limits");
    }
    if (!(ms.state & arm_module_status_t::STATE_HOME)) {
      throw RobotError("module " + std::to_string(ms.module_id) +
                       " is not homed: home the arm first");
    }
  }
  for (int k = 0; k < 4; ++k) {
    if (!seen[k])
      throw RobotError("ARM_STATUS has no module " + std::to_string(k + 1) +
                       " (the arm has modules 1..4)");
  }
  return a;
}

vsgrasp_lcm::arm_command_t Command(int8_t mode, const ArmJoints& target, const Options& o,
                                   int64_t utime, int64_t seq) {
  vsgrasp_lcm::arm_command_t msg{};
  msg.utime = utime;
  msg.seq = seq;
  msg.source_image_utime = 0;
  msg.num_modules = 4;
  msg.modules.resize(4);
  for (int k = 0; k < 4; ++k) {
    arm_module_command_t& m = msg.modules[k];
    m = arm_module_command_t{};
    m.module_id = static_cast<int8_t>(kModuleIds[k]);
    m.mode = mode;
    m.position_rad = target[k];
    m.velocity_rad_s = 0;
    m.max_velocity_rad_s = o.speed;
    m.max_acceleration_rad_s2 = o.accel;
  }
  return msg;
}

// Moves to `target` and returns once every module is still (ramp ended, |v| small,
// within 0.02 rad of the target) for settle_s. Resends the command once if the
// arm did not start (a lost message).
void MoveAndSettle(Session& s, const ArmJoints& target, const Options& o, int64_t* seq) {
  const int64_t t0 = s.Now();
  s.Publish(Command(arm_module_command_t::MODE_POSITION_RAMP, target, o, t0, (*seq)++));
  bool resent = false;
  int64_t still_since = -1;
  while (true) {
    s.Spin();
    const int64_t now = s.Now();
    const ArmState a = ReadArm(s.status());
    bool still = true, near = true;
    for (int k = 0; k < 4; ++k) {
      if (std::abs(a.velocity[k]) > 0.002 || (a.state[k] & arm_module_status_t::STATE_MOTION))
        still = false;
      if (std::abs(a.position[k] - target[k]) > 0.02) near = false;
    }
    if (still && near) {
      if (still_since < 0) still_since = now;
      if ((now - still_since) * 1e-6 >= o.settle_s) return;
    } else {
      still_since = -1;
    }
    if (!resent && still && !near && (now - t0) * 1e-6 > 1.0) {
      s.Publish(Command(arm_module_command_t::MODE_POSITION_RAMP, target, o, now, (*seq)++));
      resent = true;
    }
    if ((now - t0) * 1e-6 > o.move_timeout_s) {
      char b[200];
      std::snprintf(b, sizeof(b), "the move to [%.3f %.3f %.3f %.3f] did not settle within %.1f s",
                    target[0], target[1], target[2], target[3], o.move_timeout_s);
      throw RobotError(b);
    }
  }
}

double Deg(double r) { return r * 180 / M_PI; }

// DIR/views.json: {"views": [{"name", "joints": [4], "image": FILE}]}, images beside it.
void SaveViews(const std::string& dir, const std::vector<BoardView>& views) {
  nlohmann::json list = nlohmann::json::array();
  for (const BoardView& v : views) {
    const std::string file = v.name + ".png";
    if (!cv::imwrite(dir + "/" + file, v.image))
      throw std::runtime_error("cannot write " + dir + "/" + file);
    list.push_back({{"name", v.name},
                    {"joints", {v.joints[0], v.joints[1], v.joints[2], v.joints[3]}},
                    {"image", file}});
  }
  std::ofstream f(dir + "/views.json");
  f << nlohmann::json{{"views", list}}.dump(1) << "\n";
  if (!f) throw std::runtime_error("cannot write " + dir + "/views.json");
}

std::vector<BoardView> LoadViews(const std::string& dir) {
  std::ifstream in(dir + "/views.json");
  if (!in) throw CliError("--from-views: cannot read '" + dir + "/views.json'");
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(in);
  } catch (const nlohmann::json::exception& e) {
    throw CliError("--from-views: " + dir + "/views.json is not valid JSON: " + e.what());
  }
  if (!j.is_object() || !j.contains("views") || !j["views"].is_array()) {
    throw CliError("--from-views: " + dir + "/views.json: expected {\"views\": [...]}");
  }
  std::vector<BoardView> views;
  for (size_t i = 0; i < j["views"].size(); ++i) {
    const nlohmann::json& e = j["views"][i];
    const std::string what = "views[" + std::to_string(i) + "]";
    if (!e.is_object() || !e.contains("joints") || !e["joints"].is_array() ||
        e["joints"].size() != 4 || !e.contains("image") || !e["image"].is_string()) {
      throw CliError("--from-views: " + what +
                     ": expected {\"name\", \"joints\": [4 numbers], \"image\": FILE}");
    }
    BoardView v;
    v.name = e.value("name", what);
    for (int k = 0; k < 4; ++k)
      v.joints[k] = cli::FiniteNumberFromJson(e["joints"][k], what + ".joints");
    v.image = cv::imread(dir + "/" + e["image"].get<std::string>(),
                         cv::IMREAD_COLOR);  // empty: rejected later
    views.push_back(std::move(v));
  }
  return views;
}

int Finish(const Options& o, const std::vector<BoardView>& views, const nlohmann::json& extra,
           const std::optional<Transform>& truth);

int Run(int argc, char** argv) {
  const Options o = ParseOptions(argc, argv);
  const MovementSet movements =
      o.movements_file.empty() ? DefaultMovements() : ReadMovements(o.movements_file);
  if (!o.save_images.empty()) {
    struct stat st {};
    if (stat(o.save_images.c_str(), &st) != 0 || !S_ISDIR(st.st_mode)) {
      throw CliError("--save-images: '" + o.save_images + "' is not a directory");
    }
  }
  if (!o.from_views.empty())
    return Finish(o, LoadViews(o.from_views), nlohmann::json::object(), std::nullopt);
  runtime::InstallStopHandlers();
  std::unique_ptr<lcm::LCM> lcm = runtime::OpenLcm();
  Session s(lcm.get(), o);
  int64_t seq = 0;
  std::vector<BoardView> views;
  ArmJoints start{};
  bool started = false;
  int64_t protocol0 = 0;
  const int64_t wall0 = runtime::WallUtime();
  try {
    std::fprintf(stderr, "%s: waiting for ARM_STATUS%s\n", kTool,
                 o.sim_clock ? " (on SIM_CLOCK)" : "");
    while (!s.have_status() || s.Now() < 0) s.Spin();
    start = ReadArm(s.status()).position;
    started = true;
    protocol0 = s.Now();
    const std::vector<ArmJoints> targets = Targets(movements, start);
    // Start, then always the nearest remaining target (largest joint change):
    // the same views in a shorter tour.
    std::vector<ArmJoints> visit = {start};
    std::vector<ArmJoints> left = targets;
    while (!left.empty()) {
      size_t best = 0;
      double best_d = 1e9;
      for (size_t k = 0; k < left.size(); ++k) {
        double d = 0;
        for (int m = 0; m < 4; ++m) d = std::max(d, std::abs(left[k][m] - visit.back()[m]));
        if (d < best_d) {
          best_d = d;
          best = k;
        }
      }
      visit.push_back(left[best]);
      left.erase(left.begin() + best);
    }
    for (size_t i = 0; i < visit.size(); ++i) {
      MoveAndSettle(s, visit[i], o, &seq);
      s.RequestImage(s.Now());
      const int64_t asked = s.Now();
      while (!s.image_ready()) {
        s.Spin();
        ReadArm(s.status());  // a module error while waiting is still an error
        if ((s.Now() - asked) * 1e-6 > 3.0)
          throw RobotError("no CAMERA_IMAGE within 3 s of the arm settling");
      }
      BoardView v;
      char name[32];
      std::snprintf(name, sizeof(name), "view_%02zu", i);
      v.name = name;
      v.joints = ReadArm(s.status()).position;  // measured, while still
      v.image = s.image();
      std::fprintf(stderr, "%s: %s at [%.3f %.3f %.3f %.3f] rad\n", kTool, name, v.joints[0],
                   v.joints[1], v.joints[2], v.joints[3]);
      views.push_back(std::move(v));
    }
    MoveAndSettle(s, start, o, &seq);  // back where it started
  } catch (const RobotError& e) {
    // Halt every module (harmless if the driver is gone), then report.
    const int64_t now = s.Now() < 0 ? 0 : s.Now();
    s.Publish(
        Command(arm_module_command_t::MODE_HALT, started ? start : ArmJoints{}, o, now, seq++));
    s.Acknowledge();
    std::fprintf(stderr, "%s: error: %s; arm halted\n", kTool, e.what());
    return 3;
  }
  s.Acknowledge();
  const double wall_s = (runtime::WallUtime() - wall0) * 1e-6;
  const double protocol_s = (s.Now() - protocol0) * 1e-6;
  std::fprintf(stderr, "%s: %zu views in %.1f s (%.1f s of %s time)\n", kTool, views.size(), wall_s,
               protocol_s, o.sim_clock ? "simulated" : "wall");
  if (!o.save_images.empty()) SaveViews(o.save_images, views);
  nlohmann::json extra = {{"wall_s", wall_s}, {"protocol_s", protocol_s}};
  if (o.ground_truth) extra["ground_truth_base_drift_mm"] = 10 * s.base_drift_cm();
  return Finish(o, views, extra, s.truth_ee_T_cam());
}

int Finish(const Options& o, const std::vector<BoardView>& views, const nlohmann::json& extra,
           const std::optional<Transform>& truth_opt) {
  const Result result = Calibrate(views, o.settings);
  nlohmann::json out = HandEyeFileJson(result);
  for (const auto& item : extra.items()) out[item.key()] = item.value();
  auto intrinsics_json = [](const CameraModel& c) {
    std::vector<double> d(c.distortion.begin<double>(), c.distortion.end<double>());
    return nlohmann::json{{"fx", c.K(0, 0)},
                          {"fy", c.K(1, 1)},
                          {"cx", c.K(0, 2)},
                          {"cy", c.K(1, 2)},
                          {"distortion", d}};
  };
  if (result.intrinsics.status != CalibrationStatus::kTooFewImages) {
    out["intrinsics_zhang"] = intrinsics_json(result.intrinsics.camera);
    out["intrinsics_zhang"]["std_px"] = {
        result.intrinsics.intrinsics_std_px[0], result.intrinsics.intrinsics_std_px[1],
        result.intrinsics.intrinsics_std_px[2], result.intrinsics.intrinsics_std_px[3]};
  }
  if (result.handeye_solved) out["intrinsics"] = intrinsics_json(result.camera);
  if (truth_opt && result.handeye_solved) {
    const Transform& truth = *truth_opt;
    const Transform& X = result.ee_T_cam;
    nlohmann::json gt = nlohmann::json::object();
    for (const HandEyeSolution& sol : result.handeye.solutions) {
      if (!sol.ok) continue;
      gt[HandEyeMethodName(sol.method)] = {
          {"translation_mm", 10 * (sol.ee_T_cam.translation() - truth.translation()).norm()},
          {"rotation_deg",
           Deg(Eigen::AngleAxisd(sol.ee_T_cam.linear() * truth.linear().transpose()).angle())}};
    }
    gt["joint"] = {
        {"translation_mm", 10 * (X.translation() - truth.translation()).norm()},
        {"rotation_deg", Deg(Eigen::AngleAxisd(X.linear() * truth.linear().transpose()).angle())}};
    out["ground_truth_error"] = {
        {"translation_mm", 10 * (X.translation() - truth.translation()).norm()},
        {"rotation_deg", Deg(Eigen::AngleAxisd(X.linear() * truth.linear().transpose()).angle())},
        {"methods", gt}};
  }
  for (const std::string& p : result.problems)
    std::fprintf(stderr, "%s: problem: %s\n", kTool, p.c_str());
  for (const std::string& a : result.advice)
    std::fprintf(stderr, "%s: advice: %s\n", kTool, a.c_str());
  if (!result.accepted) {
    out["written"] = false;
    std::printf("%s\n", out.dump().c_str());
    std::fprintf(stderr, "%s: calibration refused; nothing written\n", kTool);
    return 4;
  }
  SaveCameraFile(o.camera_out, result.camera);
  {
    std::ofstream f(o.handeye_out);
    f << HandEyeFileJson(result).dump(2) << "\n";
    if (!f) throw std::runtime_error("cannot write '" + o.handeye_out + "'");
  }
  out["written"] = true;
  out["camera_file"] = o.camera_out;
  out["handeye_file"] = o.handeye_out;
  std::printf("%s\n", out.dump().c_str());
  std::fprintf(stderr, "%s: wrote %s and %s\n", kTool, o.camera_out.c_str(), o.handeye_out.c_str());
  return 0;
}

}  // namespace
}  // namespace vsgrasp::handeye_cal

int main(int argc, char** argv) {
  return vsgrasp::cli::RunCli("vsgrasp-calibrate-handeye", vsgrasp::handeye_cal::Run, argc, argv);
}
