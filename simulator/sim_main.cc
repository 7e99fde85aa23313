// vsgrasp-sim: the simulated robot on the vsgrasp LCM protocol (lcmtypes/README.md).
// A thin shell: World + RobotSim + CameraRenderer do the work; this file parses the
// command line and the scenario, turns messages into driver calls and publishes the
// state on the channels and at the rates of the README.
//
//   vsgrasp-sim [--scenario FILE] [--seed N] [--realtime | --fast] [--duration S]
//               [--sync NAME...]
//
// Time: ticks of 1 ms simulated (the physics steps at the model's timestep). In
// --realtime each tick is paced to the wall clock and messages carry wall utime;
// in --fast ticks run as fast as possible, each published on SIM_CLOCK, messages
// carry simulated utime (us since the episode start), and with --sync the next tick
// waits until every named process acknowledged this one on SIM_CLOCK_ACK (a silent
// process is an error after --sync-timeout seconds of wall time, default 10).

#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <algorithm>
#include <map>
#include <random>
#include <set>
#include <string>
#include <thread>
#include <vector>

#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>

#include "lcmtypes/channels.h"
#include "lcmtypes/runtime/runtime.h"
#include "simulator/camera_renderer.h"
#include "simulator/gl_context.h"
#include "simulator/robot_sim.h"
#include "simulator/world.h"
#include "tools/common/cli.h"
#include "vsgrasp_lcm/arm_command_t.hpp"
#include "vsgrasp_lcm/arm_status_t.hpp"
#include "vsgrasp_lcm/base_command_t.hpp"
#include "vsgrasp_lcm/base_status_t.hpp"
#include "vsgrasp_lcm/camera_info_t.hpp"
#include "vsgrasp_lcm/estop_t.hpp"
#include "vsgrasp_lcm/gripper_command_t.hpp"
#include "vsgrasp_lcm/gripper_status_t.hpp"
#include "vsgrasp_lcm/ground_truth_t.hpp"
#include "vsgrasp_lcm/image_t.hpp"
#include "vsgrasp_lcm/sim_clock_ack_t.hpp"
#include "vsgrasp_lcm/sim_clock_t.hpp"

namespace vsgrasp::sim {
namespace {

using cli::CliError;
using nlohmann::json;

struct Options {
  std::string scenario;
  uint64_t seed = 0;
  bool fast = false;
  double duration_s = -1;
  std::vector<std::string> sync;
  double sync_timeout_s = 10.0;
};

// ---- Scenario (JSON). Every key is checked; an unknown one is an error, so a typo
// never silently changes nothing. ----
struct Scenario {
  BasePose2d robot_start;
  std::array<double, 4> arm_start = {0.0, 0.0, 0.0, 0.0};
  bool modules_homed = true;
  double light_scale = 1.0;
  double slip_long = -1, slip_yaw = -1;  // < 0: the model's defaults
  std::map<std::string, std::pair<Eigen::Vector3d, double>> objects;  // body -> (p_m, yaw)
  double image_noise_std = 0;       // grey levels
  int drop_every_nth_frame = 0;     // 0: none
  double added_latency_s = 0;       // images published this long after capture
  int error_module_id = 0;          // inject an arm module error ...
  double error_time_s = -1;         // ... at this simulated time
};

void CheckKeys(const json& j, const std::set<std::string>& allowed, const std::string& where) {
  if (!j.is_object()) throw CliError(where + " must be a JSON object");
  for (auto it = j.begin(); it != j.end(); ++it) {
    if (!allowed.count(it.key())) throw CliError(where + ": unknown key '" + it.key() + "'");
  }
}

double Num(const json& j, const std::string& what, double lo, double hi) {
  const double v = cli::FiniteNumberFromJson(j, what);
  if (v < lo || v > hi) {
    throw CliError(what + " = " + std::to_string(v) + " is outside [" + std::to_string(lo) + ", " +
                   std::to_string(hi) + "]");
  }
  return v;
}

Scenario LoadScenario(const std::string& path, const World& world) {
  Scenario s;
  if (path.empty()) return s;
  std::ifstream in(path);
  if (!in) throw CliError("cannot read scenario file '" + path + "'");
  json j;
  try {
    j = json::parse(in);
  } catch (const json::exception& e) {
    throw CliError("scenario '" + path + "' is not valid JSON: " + e.what());
  }
  CheckKeys(j, {"robot_start", "arm_start", "modules_homed", "lighting", "track_slip", "objects", "faults"},
            "scenario");
  if (j.contains("robot_start")) {
    const json& r = j["robot_start"];
    CheckKeys(r, {"x_m", "y_m", "yaw_rad"}, "robot_start");
    s.robot_start.x_m = Num(r.value("x_m", json(0.0)), "robot_start.x_m", -10, 10);
    s.robot_start.y_m = Num(r.value("y_m", json(0.0)), "robot_start.y_m", -10, 10);
    s.robot_start.yaw_rad = Num(r.value("yaw_rad", json(0.0)), "robot_start.yaw_rad", -M_PI, M_PI);
  }
  if (j.contains("arm_start")) {
    const json& a = j["arm_start"];
    if (!a.is_array() || a.size() != 4) throw CliError("arm_start must be 4 angles (rad), module ids 1..4");
    for (int i = 0; i < 4; ++i) {
      s.arm_start[i] = Num(a[i], "arm_start[" + std::to_string(i) + "]", world.config().arm_soft_min_rad[i],
                           world.config().arm_soft_max_rad[i]);
    }
  }
  if (j.contains("modules_homed")) {
    if (!j["modules_homed"].is_boolean()) throw CliError("modules_homed must be true or false");
    s.modules_homed = j["modules_homed"];
  }
  if (j.contains("lighting")) {
    CheckKeys(j["lighting"], {"scale"}, "lighting");
    s.light_scale = Num(j["lighting"].value("scale", json(1.0)), "lighting.scale", 0.0, 5.0);
  }
  if (j.contains("track_slip")) {
    CheckKeys(j["track_slip"], {"longitudinal", "yaw"}, "track_slip");
    s.slip_long = Num(j["track_slip"].value("longitudinal", json(world.config().base_slip_long)),
                      "track_slip.longitudinal", 0.0, 0.9);
    s.slip_yaw = Num(j["track_slip"].value("yaw", json(world.config().base_slip_yaw)), "track_slip.yaw", 0.0, 0.9);
  }
  if (j.contains("objects")) {
    const json& objects = j["objects"];
    if (!objects.is_object()) throw CliError("objects must map body names to poses");
    const std::vector<std::string> bodies = world.FreeBodies();
    for (auto it = objects.begin(); it != objects.end(); ++it) {
      if (std::find(bodies.begin(), bodies.end(), it.key()) == bodies.end()) {
        throw CliError("objects: the scene has no movable object '" + it.key() + "'");
      }
      const std::string where = "objects." + it.key();
      CheckKeys(it.value(), {"p_m", "yaw_rad"}, where);
      const json& p = it.value().at("p_m");
      if (!p.is_array() || p.size() != 3) throw CliError(where + ".p_m must be [x, y, z] in metres");
      const Eigen::Vector3d pos(Num(p[0], where + ".p_m[0]", -10, 10), Num(p[1], where + ".p_m[1]", -10, 10),
                                Num(p[2], where + ".p_m[2]", 0, 3));
      s.objects[it.key()] = {pos, Num(it.value().value("yaw_rad", json(0.0)), where + ".yaw_rad", -M_PI, M_PI)};
    }
  }
  if (j.contains("faults")) {
    const json& f = j["faults"];
    CheckKeys(f, {"image_noise_std", "drop_every_nth_frame", "added_latency_s", "module_error"}, "faults");
    if (f.contains("image_noise_std")) s.image_noise_std = Num(f["image_noise_std"], "faults.image_noise_std", 0, 100);
    if (f.contains("drop_every_nth_frame")) {
      s.drop_every_nth_frame = static_cast<int>(Num(f["drop_every_nth_frame"], "faults.drop_every_nth_frame", 0, 1000));
    }
    if (f.contains("added_latency_s")) s.added_latency_s = Num(f["added_latency_s"], "faults.added_latency_s", 0, 1);
    if (f.contains("module_error")) {
      const json& m = f["module_error"];
      CheckKeys(m, {"module_id", "time_s"}, "faults.module_error");
      s.error_module_id = static_cast<int>(Num(m.at("module_id"), "faults.module_error.module_id", 1, 4));
      s.error_time_s = Num(m.at("time_s"), "faults.module_error.time_s", 0, 1e6);
    }
  }
  return s;
}

vsgrasp_lcm::pose_t PoseMsg(const Transform& T_cm) {
  vsgrasp_lcm::pose_t p;
  for (int i = 0; i < 3; ++i) p.position_m[i] = T_cm.translation()[i] / 100.0;
  const Eigen::Quaterniond q(T_cm.linear());
  p.orientation_wxyz[0] = q.w();
  p.orientation_wxyz[1] = q.x();
  p.orientation_wxyz[2] = q.y();
  p.orientation_wxyz[3] = q.z();
  return p;
}

bool AllFinite(std::initializer_list<double> values) {
  for (double v : values) {
    if (!std::isfinite(v)) return false;
  }
  return true;
}

// Receives commands and turns them into driver calls. Malformed messages are logged
// (stderr), counted in the heartbeat, and ignored as a whole.
class CommandHandler {
 public:
  CommandHandler(RobotSim* sim, runtime::HeartbeatPublisher* heartbeat) : sim_(sim), hb_(heartbeat) {}

  void OnBase(const lcm::ReceiveBuffer*, const std::string&, const vsgrasp_lcm::base_command_t* msg) {
    const double now = sim_->now_s();
    using M = vsgrasp_lcm::base_command_t;
    if (!AllFinite({msg->v_m_s, msg->w_rad_s})) return Reject("BASE_COMMAND with a non-finite value");
    if (msg->mode == M::MODE_VELOCITY) {
      if (sim_->base().CommandVelocity(msg->v_m_s, msg->w_rad_s, now) == CommandStatus::kIgnoredInState) {
        ++ignored_base_;  // motors off or e-stopped: not malformed, the driver's state
      }
    } else if (msg->mode == M::MODE_STOP) {
      sim_->base().CommandStop(now);
    } else if (msg->mode == M::MODE_ENABLE) {
      sim_->base().CommandEnable(now);
    } else {
      Reject("BASE_COMMAND with unknown mode " + std::to_string(msg->mode));
    }
  }

  void OnArm(const lcm::ReceiveBuffer*, const std::string&, const vsgrasp_lcm::arm_command_t* msg) {
    using M = vsgrasp_lcm::arm_module_command_t;
    // Validate the whole message first: a driver never acts on part of one.
    if (msg->num_modules != static_cast<int>(msg->modules.size())) return Reject("ARM_COMMAND size mismatch");
    for (const M& m : msg->modules) {
      if (m.module_id < kFirstModuleId || m.module_id >= kFirstModuleId + 4) {
        return Reject("ARM_COMMAND for unknown module id " + std::to_string(m.module_id));
      }
      if (!AllFinite({m.position_rad, m.velocity_rad_s, m.max_velocity_rad_s, m.max_acceleration_rad_s2})) {
        return Reject("ARM_COMMAND with a non-finite value");
      }
      if (m.mode != M::MODE_NONE && m.mode != M::MODE_RESET && m.mode != M::MODE_HOME && m.mode != M::MODE_HALT &&
          m.mode != M::MODE_POSITION_RAMP && m.mode != M::MODE_VELOCITY) {
        return Reject("ARM_COMMAND with unknown mode " + std::to_string(m.mode));
      }
    }
    const double now = sim_->now_s();
    for (const M& m : msg->modules) {
      PowercubeModule& module = sim_->module(m.module_id - kFirstModuleId);
      switch (m.mode) {
        case M::MODE_RESET: module.Reset(now); break;
        case M::MODE_HOME: module.Home(now); break;
        case M::MODE_HALT: module.Halt(now); break;
        case M::MODE_POSITION_RAMP:
          module.MoveRamp(m.position_rad, m.max_velocity_rad_s, m.max_acceleration_rad_s2, now);
          break;
        case M::MODE_VELOCITY: module.MoveVelocity(m.velocity_rad_s, now); break;
        default: break;
      }
    }
  }

  void OnGripper(const lcm::ReceiveBuffer*, const std::string&, const vsgrasp_lcm::gripper_command_t* msg) {
    using M = vsgrasp_lcm::gripper_command_t;
    GripperCommandStatus status = GripperCommandStatus::kAccepted;
    switch (msg->mode) {
      case M::MODE_HALT: status = sim_->gripper().Halt(); break;
      case M::MODE_MOVE: status = sim_->gripper().Move(msg->width_m, msg->speed_m_s); break;
      case M::MODE_GRIP: status = sim_->gripper().Grip(msg->force_n, msg->speed_m_s); break;
      case M::MODE_RESET: status = sim_->gripper().Reset(); break;
      case M::MODE_HOME: status = sim_->gripper().Home(); break;
      default: return Reject("GRIPPER_COMMAND with unknown mode " + std::to_string(msg->mode));
    }
    if (status == GripperCommandStatus::kRejectedNonFinite || status == GripperCommandStatus::kRejectedInvalid) {
      Reject("GRIPPER_COMMAND with a non-finite or out-of-range value");
    }
  }

  void OnEstop(const lcm::ReceiveBuffer*, const std::string&, const vsgrasp_lcm::estop_t* msg) {
    if (!msg->engaged) return;  // released: the base waits for MODE_ENABLE
    sim_->base().EStop();
    for (int i = 0; i < 4; ++i) sim_->module(i).Halt(sim_->now_s());
    sim_->gripper().Halt();
  }

  void OnAck(const lcm::ReceiveBuffer*, const std::string&, const vsgrasp_lcm::sim_clock_ack_t* msg) {
    acks_[msg->process] = std::max(acks_[msg->process], msg->tick);
  }
  int64_t AckedTick(const std::string& process) const {
    auto it = acks_.find(process);
    return it == acks_.end() ? -1 : it->second;
  }

 private:
  void Reject(const std::string& why) {
    std::fprintf(stderr, "vsgrasp-sim: ignored malformed message: %s\n", why.c_str());
    hb_->CountError();
  }
  RobotSim* sim_;
  runtime::HeartbeatPublisher* hb_;
  std::map<std::string, int64_t> acks_;
  int64_t ignored_base_ = 0;
};

Options ParseOptions(int argc, char** argv) {
  Options o;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    auto value = [&](const char* name) -> std::string {
      if (i + 1 >= argc) throw CliError(std::string(name) + " needs a value");
      return argv[++i];
    };
    if (a == "--scenario") {
      o.scenario = value("--scenario");
    } else if (a == "--seed") {
      const double seed = cli::ParseFiniteDouble(value("--seed"), "--seed");
      if (seed < 0 || seed != std::floor(seed) || seed > 9.0e15) throw CliError("--seed must be a whole number >= 0");
      o.seed = static_cast<uint64_t>(seed);
    } else if (a == "--fast") {
      o.fast = true;
    } else if (a == "--realtime") {
      o.fast = false;
    } else if (a == "--duration") {
      o.duration_s = cli::ParseFiniteDouble(value("--duration"), "--duration");
      if (o.duration_s <= 0) throw CliError("--duration must be > 0 seconds");
    } else if (a == "--sync-timeout") {
      o.sync_timeout_s = cli::ParseFiniteDouble(value("--sync-timeout"), "--sync-timeout");
      if (o.sync_timeout_s <= 0) throw CliError("--sync-timeout must be > 0 seconds");
    } else if (a == "--sync") {
      while (i + 1 < argc && argv[i + 1][0] != '-') o.sync.push_back(argv[++i]);
      if (o.sync.empty()) throw CliError("--sync needs at least one process name");
    } else if (a == "--help" || a == "-h") {
      std::printf(
          "usage: vsgrasp-sim [--scenario FILE] [--seed N] [--realtime | --fast] [--duration S]\n"
          "                   [--sync NAME...] [--sync-timeout S]\n");
      std::exit(0);
    } else {
      throw CliError("unknown argument '" + a + "' (see --help)");
    }
  }
  if (!o.sync.empty() && !o.fast) throw CliError("--sync needs --fast (real time is paced by the wall clock)");
  return o;
}

int Run(int argc, char** argv) {
  const Options opt = ParseOptions(argc, argv);
  World world(World::DefaultSceneFile());
  const Scenario scenario = LoadScenario(opt.scenario, world);
  world.SetBasePose(scenario.robot_start);
  world.SetArmPositions(scenario.arm_start);
  world.SetLightScale(scenario.light_scale);
  if (scenario.slip_long >= 0) world.SetBaseSlip(scenario.slip_long, scenario.slip_yaw);
  for (const auto& [body, pose] : scenario.objects) {
    world.SetBodyPose(body, pose.first, Eigen::Quaterniond(Eigen::AngleAxisd(pose.second, Eigen::Vector3d::UnitZ())));
  }
  RobotSim sim(&world, scenario.modules_homed);
  HeadlessGlContext gl;
  const PinholeIntrinsics intrinsics = PinholeIntrinsics::Reference();
  CameraRenderer renderer(world.model(), world.CameraId(), intrinsics);
  std::mt19937_64 rng(opt.seed);

  runtime::InstallStopHandlers();
  std::unique_ptr<lcm::LCM> lcm = runtime::OpenLcm();
  runtime::HeartbeatPublisher heartbeat(lcm.get(), "SIM");
  CommandHandler handler(&sim, &heartbeat);
  lcm->subscribe(channels::kBaseCommand, &CommandHandler::OnBase, &handler);
  lcm->subscribe(channels::kArmCommand, &CommandHandler::OnArm, &handler);
  lcm->subscribe(channels::kGripperCommand, &CommandHandler::OnGripper, &handler);
  lcm->subscribe(channels::kEstop, &CommandHandler::OnEstop, &handler);
  lcm->subscribe(channels::kSimClockAck, &CommandHandler::OnAck, &handler);

  // Start positions of the objects, for lift_m; ids from the marks' payloads.
  std::map<std::string, std::string> ids;
  for (const MarkInfo& m : world.marks()) ids[m.object_body] = m.payload_text.substr(0, 3);
  std::map<std::string, double> start_z;
  for (const std::string& b : world.FreeBodies()) start_z[b] = world.world_T_body_cm(b).translation().z();

  using Clock = std::chrono::steady_clock;
  const auto wall_start = Clock::now();
  const int64_t wall_start_utime = runtime::WallUtime();
  constexpr int64_t kTickUs = 1000;
  int64_t tick = 0, frames = 0, seq_base = 0, seq_arm = 0, seq_grip = 0, seq_gt = 0, seq_img = 0;
  bool error_injected = false;
  cv::Mat rgb;
  struct PendingImage {
    int64_t publish_at_us;
    vsgrasp_lcm::image_t msg;
  };
  std::vector<PendingImage> pending;
  heartbeat.SetState(vsgrasp_lcm::heartbeat_t::STATE_RUNNING);
  int exit_code = 0;

  while (!runtime::StopRequested()) {
    const int64_t sim_us = tick * kTickUs;
    if (opt.duration_s > 0 && sim_us >= static_cast<int64_t>(std::llround(opt.duration_s * 1e6))) break;
    // Protocol time of this tick.
    const int64_t utime = opt.fast ? sim_us : wall_start_utime + sim_us;
    if (opt.fast) {
      vsgrasp_lcm::sim_clock_t clock;
      clock.utime = sim_us;
      clock.tick = tick;
      const double wall_s = std::chrono::duration<double>(Clock::now() - wall_start).count();
      clock.real_time_factor = wall_s > 0 ? sim_us * 1e-6 / wall_s : 0.0;
      lcm->publish(channels::kSimClock, &clock);
      // Synchronous: wait for every --sync process to acknowledge this tick.
      const auto deadline = Clock::now() + std::chrono::duration<double>(opt.sync_timeout_s);
      for (const std::string& name : opt.sync) {
        while (handler.AckedTick(name) < tick && !runtime::StopRequested()) {
          if (Clock::now() > deadline) {
            std::fprintf(stderr, "vsgrasp-sim: error: process '%s' did not acknowledge tick %lld within %.1f s\n",
                         name.c_str(), static_cast<long long>(tick), opt.sync_timeout_s);
            heartbeat.SetState(vsgrasp_lcm::heartbeat_t::STATE_ERROR, "sync timeout: " + name);
            heartbeat.Tick(utime, true);
            return 4;
          }
          runtime::HandleFor(*lcm, 1);
        }
      }
      runtime::DrainLcm(*lcm);
    } else {
      // Real time: sleep until this tick's wall time, handling messages meanwhile.
      const auto due = wall_start + std::chrono::microseconds(sim_us);
      while (Clock::now() < due) {
        const int ms = static_cast<int>(std::chrono::duration_cast<std::chrono::milliseconds>(due - Clock::now()).count());
        if (ms > 0) {
          runtime::HandleFor(*lcm, ms);
        } else {
          std::this_thread::sleep_until(due);
        }
      }
      runtime::DrainLcm(*lcm);
    }

    // Physics up to this tick's time.
    const double t = sim_us * 1e-6;
    while (world.time_s() < t - 1e-9) sim.Step();
    if (!error_injected && scenario.error_module_id > 0 && t >= scenario.error_time_s) {
      sim.module(scenario.error_module_id - kFirstModuleId).InjectError();
      error_injected = true;
    }

    // Publishing schedule (lcmtypes/README.md rates).
    if (tick % 10 == 0) {  // ARM_STATUS, 100 Hz
      vsgrasp_lcm::arm_status_t msg;
      msg.utime = utime;
      msg.seq = seq_arm++;
      msg.num_modules = 4;
      for (int i = 0; i < 4; ++i) {
        vsgrasp_lcm::arm_module_status_t m;
        m.module_id = static_cast<int8_t>(kFirstModuleId + i);
        m.position_rad = world.ArmPosition(i);
        m.velocity_rad_s = world.ArmVelocity(i);
        m.current_a = 0;  // not modelled
        m.state = sim.module(i).state();
        m.error_code = static_cast<int32_t>(sim.module(i).error());
        m.brake_active = sim.module(i).brake_active();
        msg.modules.push_back(m);
      }
      lcm->publish(channels::kArmStatus, &msg);
    }
    if (tick % 20 == 0) {  // BASE_STATUS, GRIPPER_STATUS, SIM_GROUND_TRUTH: 50 Hz
      vsgrasp_lcm::base_status_t b;
      b.utime = utime;
      b.seq = seq_base++;
      b.x_m = sim.base().odom_x_m();
      b.y_m = sim.base().odom_y_m();
      b.yaw_rad = sim.base().odom_yaw_rad();
      b.v_m_s = sim.base().track_v_m_s();
      b.w_rad_s = sim.base().track_w_rad_s();
      b.flags = sim.base().flags();
      b.battery_v = 25.2;  // [assumed] a full 24 V pack; not modelled
      b.last_command_utime =
          sim.base().last_command_s() < 0
              ? -1
              : (opt.fast ? 0 : wall_start_utime) + static_cast<int64_t>(std::llround(sim.base().last_command_s() * 1e6));
      lcm->publish(channels::kBaseStatus, &b);

      vsgrasp_lcm::gripper_status_t g;
      g.utime = utime;
      g.seq = seq_grip++;
      g.width_m = world.GripperWidth();
      g.velocity_m_s = world.GripperWidthRate();
      g.force_n = sim.gripper().force_estimate_n();
      g.state = sim.gripper().state();
      g.error_code = 0;
      g.object_detected = sim.gripper().object_detected();
      lcm->publish(channels::kGripperStatus, &g);

      vsgrasp_lcm::ground_truth_t gt;
      gt.utime = utime;
      gt.world_T_base = PoseMsg(world.world_T_base_cm());
      gt.world_T_ee = PoseMsg(world.world_T_ee_cm());
      gt.world_T_camera = PoseMsg(world.world_T_cam_cm());
      for (int i = 0; i < 3; ++i) gt.q[i] = 0.0;
      for (int i = 0; i < 3; ++i) gt.q[3 + i] = world.ArmPosition(1 + i);
      gt.gripper_width_m = world.GripperWidth();
      for (const std::string& body : world.FreeBodies()) {
        vsgrasp_lcm::object_state_t o;
        o.id = ids.count(body) ? ids[body] : body;
        o.world_T_object = PoseMsg(world.world_T_object_bottom_cm(body));
        o.world_T_mark = o.world_T_object;  // objects without a mark: their own frame
        for (const MarkInfo& m : world.marks()) {
          if (m.object_body != body) continue;
          const int g_id = mj_name2id(world.model(), mjOBJ_GEOM, m.label_geom.c_str());
          Transform T = Transform::Identity();
          const mjtNum* xm = world.data()->geom_xmat + 9 * g_id;
          T.linear() << xm[0], xm[1], xm[2], xm[3], xm[4], xm[5], xm[6], xm[7], xm[8];
          T.translation() = 100.0 * Eigen::Vector3d(world.data()->geom_xpos[3 * g_id], world.data()->geom_xpos[3 * g_id + 1],
                                                    world.data()->geom_xpos[3 * g_id + 2]);
          o.world_T_mark = PoseMsg(T);
        }
        o.held = world.IsHeld(body) && !world.TouchesOtherThanJaws(body);
        o.lift_m = (world.world_T_body_cm(body).translation().z() - start_z[body]) / 100.0;
        gt.objects.push_back(o);
      }
      gt.num_objects = static_cast<int32_t>(gt.objects.size());
      lcm->publish(channels::kSimGroundTruth, &gt);
      (void)seq_gt;
    }
    // CAMERA_IMAGE at 30 Hz: frame n is captured at n / 30 s (the tick it falls in).
    const int64_t frame_us = (frames * 1000000 + 29) / 30;
    if (sim_us >= frame_us) {
      const int64_t n = frames++;
      renderer.Render(world.model(), world.data(), &rgb);
      if (scenario.image_noise_std > 0) {
        cv::Mat noise(rgb.size(), CV_16SC3);
        cv::theRNG().state = rng();
        cv::randn(noise, 0.0, scenario.image_noise_std);
        cv::Mat noisy;
        rgb.convertTo(noisy, CV_16SC3);
        noisy += noise;
        noisy.convertTo(rgb, CV_8UC3);
      }
      const bool dropped = scenario.drop_every_nth_frame > 0 && (n + 1) % scenario.drop_every_nth_frame == 0;
      if (!dropped) {
        vsgrasp_lcm::image_t img;
        img.utime = utime;
        img.seq = n;  // the source's frame counter: a dropped frame leaves a gap
        img.camera_id = "sim_ee_camera";
        img.width = rgb.cols;
        img.height = rgb.rows;
        img.stride = rgb.cols * 3;
        img.pixel_format = vsgrasp_lcm::image_t::FORMAT_RGB8;
        img.size = static_cast<int32_t>(rgb.total() * 3);
        img.data.assign(rgb.data, rgb.data + img.size);
        pending.push_back({sim_us + static_cast<int64_t>(std::llround(scenario.added_latency_s * 1e6)), std::move(img)});
      }
      (void)seq_img;
    }
    for (size_t i = 0; i < pending.size();) {
      if (pending[i].publish_at_us <= sim_us) {
        lcm->publish(channels::kCameraImage, &pending[i].msg);
        pending.erase(pending.begin() + static_cast<long>(i));
      } else {
        ++i;
      }
    }
    if (tick % 1000 == 0) {  // CAMERA_INFO, 1 Hz
      vsgrasp_lcm::camera_info_t info;
      info.utime = utime;
      info.camera_id = "sim_ee_camera";
      info.width = intrinsics.width_px;
      info.height = intrinsics.height_px;
      const Eigen::Matrix3d K = intrinsics.K();
      for (int r = 0; r < 3; ++r) {
        for (int c = 0; c < 3; ++c) info.K[3 * r + c] = K(r, c);
      }
      info.num_distortion = 5;
      info.distortion.assign(5, 0.0);  // the simulated lens is an ideal pinhole
      lcm->publish(channels::kCameraInfo, &info);
    }
    heartbeat.Tick(utime);
    ++tick;
  }

  heartbeat.SetState(vsgrasp_lcm::heartbeat_t::STATE_STOPPING);
  heartbeat.Tick(opt.fast ? tick * kTickUs : runtime::WallUtime(), true);
  const double wall_s = std::chrono::duration<double>(Clock::now() - wall_start).count();
  const double sim_s = world.time_s();
  // A digest of the final physical state and the last image, so runs can be compared
  // bit for bit (FNV-1a; on stderr, so stdout's last line stays the summary).
  uint64_t digest = 1469598103934665603ull;
  auto mix = [&digest](const void* p, size_t n) {
    for (size_t i = 0; i < n; ++i) digest = (digest ^ static_cast<const uint8_t*>(p)[i]) * 1099511628211ull;
  };
  mix(world.data()->qpos, sizeof(mjtNum) * world.model()->nq);
  mix(world.data()->qvel, sizeof(mjtNum) * world.model()->nv);
  if (!rgb.empty()) mix(rgb.data, rgb.total() * rgb.elemSize());
  std::fprintf(stderr, "vsgrasp-sim: final state digest %016llx\n", static_cast<unsigned long long>(digest));
  if (opt.duration_s > 0) {
    json summary = {{"sim_s", sim_s}, {"wall_s", wall_s}, {"frames", frames},
                    {"real_time_factor", wall_s > 0 ? sim_s / wall_s : 0.0}};
    std::printf("%s\n", summary.dump().c_str());
  }
  return exit_code;
}

}  // namespace
}  // namespace vsgrasp::sim

int main(int argc, char** argv) { return vsgrasp::cli::RunCli("vsgrasp-sim", vsgrasp::sim::Run, argc, argv); }
