#include "simulator/sim_process.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <functional>
#include <map>
#include <opencv2/core.hpp>
#include <set>
#include <thread>

#include "common/base/assert.h"
#include "common/io/cli.h"
#include "common/runtime/pose.h"
#include "common/runtime/realtime.h"
#include "common/runtime/runtime.h"
#include "lcmtypes/channels.h"
#include "simulator/camera_faults.h"
#include "simulator/camera_renderer.h"
#include "simulator/gl_context.h"
#include "simulator/hil_arcos_robot.h"
#include "simulator/hil_m5_bus.h"
#include "simulator/hil_port.h"
#include "simulator/robot_sim.h"
#include "simulator/viewer.h"
#include "simulator/world.h"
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

using Clock = std::chrono::steady_clock;
using nlohmann::json;

constexpr int64_t kTickUs = 1000;
constexpr int64_t kFramePeriodNumUs = 1000000;  // frame n is due at n * 1e6 / 30 us
constexpr int64_t kFrameRateHz = 30;
constexpr auto kStartupRepeat = std::chrono::milliseconds(100);
constexpr auto kWallHeartbeat = std::chrono::milliseconds(200);
constexpr auto kViewPeriod = std::chrono::milliseconds(50);

double Seconds(Clock::duration d) { return std::chrono::duration<double>(d).count(); }

bool AllFinite(std::initializer_list<double> values) {
  for (double v : values) {
    if (!std::isfinite(v)) return false;
  }
  return true;
}

double Percentile(std::vector<double> v, double p) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  return v[static_cast<size_t>(p * static_cast<double>(v.size() - 1))];
}

// The base driver's record of the last command it obeyed, for base_status_t's
// tracing fields.
struct BaseCommandTrace {
  int64_t command_utime = -1;       // the command's own utime
  int64_t applied_utime = -1;       // when the driver took it in (protocol time)
  int64_t source_image_utime = -1;  // the command's source_image_utime
};

// Receives commands and turns them into driver calls. Malformed messages are logged
// (stderr), counted in the heartbeat, and ignored as a whole.
class CommandHandler {
 public:
  // `now_utime` gives the protocol time at which a command is applied.
  // `arm_hil` / `base_hil`: that part is behind its real driver (--hil-arm /
  // --hil-base), which takes ESTOP itself.
  CommandHandler(RobotSim* sim, runtime::HeartbeatPublisher* heartbeat,
                 std::function<int64_t()> now_utime, bool arm_hil, bool base_hil)
      : sim_(sim),
        hb_(heartbeat),
        now_utime_(std::move(now_utime)),
        arm_hil_(arm_hil),
        base_hil_(base_hil) {}

  void OnBase(const lcm::ReceiveBuffer*, const std::string&,
              const vsgrasp_lcm::base_command_t* msg) {
    const double now = sim_->now_s();
    using M = vsgrasp_lcm::base_command_t;
    if (!AllFinite({msg->v_m_s, msg->w_rad_s}))
      return Reject("BASE_COMMAND with a non-finite value");
    CommandStatus status = CommandStatus::kAccepted;
    if (msg->mode == M::MODE_VELOCITY) {
      status = sim_->base().CommandVelocity(msg->v_m_s, msg->w_rad_s, now);
    } else if (msg->mode == M::MODE_STOP) {
      status = sim_->base().CommandStop(now);
    } else if (msg->mode == M::MODE_ENABLE) {
      status = sim_->base().CommandEnable(now);
    } else {
      return Reject("BASE_COMMAND with unknown mode " + std::to_string(msg->mode));
    }
    // Motors off or e-stopped: not malformed, the driver's state; not obeyed either.
    if (status != CommandStatus::kAccepted) return;
    trace_.command_utime = msg->utime;
    trace_.applied_utime = now_utime_();
    trace_.source_image_utime = msg->source_image_utime;
  }

  void OnArm(const lcm::ReceiveBuffer*, const std::string&, const vsgrasp_lcm::arm_command_t* msg) {
    using M = vsgrasp_lcm::arm_module_command_t;
    // Validate the whole message first: a driver never acts on part of one.
    if (msg->num_modules != static_cast<int>(msg->modules.size()))
      return Reject("ARM_COMMAND size mismatch");
    for (const M& m : msg->modules) {
      if (m.module_id < kFirstModuleId || m.module_id >= kFirstModuleId + 4) {
        return Reject("ARM_COMMAND for unknown module id " + std::to_string(m.module_id));
      }
      if (!AllFinite({m.position_rad, m.velocity_rad_s, m.max_velocity_rad_s,
                      m.max_acceleration_rad_s2})) {
        return Reject("ARM_COMMAND with a non-finite value");
      }
      if (m.mode != M::MODE_NONE && m.mode != M::MODE_RESET && m.mode != M::MODE_HOME &&
          m.mode != M::MODE_HALT && m.mode != M::MODE_POSITION_RAMP && m.mode != M::MODE_VELOCITY) {
        return Reject("ARM_COMMAND with unknown mode " + std::to_string(m.mode));
      }
    }
    const double now = sim_->now_s();
    for (const M& m : msg->modules) {
      PowercubeModule& module = sim_->module(m.module_id - kFirstModuleId);
      switch (m.mode) {
        case M::MODE_RESET:
          module.Reset(now);
          break;
        case M::MODE_HOME:
          module.Home(now);
          break;
        case M::MODE_HALT:
          module.Halt(now);
          break;
        case M::MODE_POSITION_RAMP:
          module.MoveRamp(m.position_rad, m.max_velocity_rad_s, m.max_acceleration_rad_s2, now);
          break;
        case M::MODE_VELOCITY:
          module.MoveVelocity(m.velocity_rad_s, now);
          break;
        default:
          break;
      }
    }
  }

  void OnGripper(const lcm::ReceiveBuffer*, const std::string&,
                 const vsgrasp_lcm::gripper_command_t* msg) {
    using M = vsgrasp_lcm::gripper_command_t;
    GripperCommandStatus status = GripperCommandStatus::kAccepted;
    switch (msg->mode) {
      case M::MODE_HALT:
        status = sim_->gripper().Halt();
        break;
      case M::MODE_MOVE:
        status = sim_->gripper().Move(msg->width_m, msg->speed_m_s);
        break;
      case M::MODE_GRIP:
        status = sim_->gripper().Grip(msg->force_n, msg->speed_m_s);
        break;
      case M::MODE_RESET:
        status = sim_->gripper().Reset();
        break;
      case M::MODE_HOME:
        status = sim_->gripper().Home();
        break;
      default:
        return Reject("GRIPPER_COMMAND with unknown mode " + std::to_string(msg->mode));
    }
    if (status == GripperCommandStatus::kRejectedNonFinite ||
        status == GripperCommandStatus::kRejectedInvalid) {
      Reject("GRIPPER_COMMAND with a non-finite or out-of-range value");
    }
  }

  void OnEstop(const lcm::ReceiveBuffer*, const std::string&, const vsgrasp_lcm::estop_t* msg) {
    if (!msg->engaged) return;  // released: the base waits for MODE_ENABLE
    if (!base_hil_) sim_->base().EStop();
    if (arm_hil_) return;
    for (int i = 0; i < 4; ++i) sim_->module(i).Halt(sim_->now_s());
    sim_->gripper().Halt();
  }

  void OnAck(const lcm::ReceiveBuffer*, const std::string&,
             const vsgrasp_lcm::sim_clock_ack_t* msg) {
    auto it = acks_.find(msg->process);
    if (it == acks_.end()) {
      acks_[msg->process] = msg->tick;
    } else {
      it->second = std::max(it->second, msg->tick);
    }
  }
  int64_t AckedTick(const std::string& process) const {
    auto it = acks_.find(process);
    return it == acks_.end() ? -1 : it->second;
  }

  const BaseCommandTrace& trace() const { return trace_; }

 private:
  void Reject(const std::string& why) {
    std::fprintf(stderr, "vsgrasp-sim: ignored malformed message: %s\n", why.c_str());
    hb_->CountError();
  }
  RobotSim* sim_;
  runtime::HeartbeatPublisher* hb_;
  std::function<int64_t()> now_utime_;
  std::map<std::string, int64_t> acks_;
  BaseCommandTrace trace_;
  bool arm_hil_, base_hil_;
};

}  // namespace

json SimSummary::ToJson() const {
  json j = {
      {"sim_s", sim_s},
      {"wall_s", wall_s},
      {"frames", frames},
      {"real_time_factor", wall_s > 0 ? sim_s / wall_s : 0.0},
      {"frames_published", frames_published},
      {"frames_dropped", frames_dropped},
      {"late_frames", late_frames},
      {"frames_skipped", frames_skipped},
      {"frame_delay_ms",
       {{"p50", frame_delay_ms_p50}, {"p99", frame_delay_ms_p99}, {"max", frame_delay_ms_max}}},
      {"render_share", wall_s > 0 ? render_s / wall_s : 0.0},
      {"physics_share", wall_s > 0 ? physics_s / wall_s : 0.0},
      {"image_share", wall_s > 0 ? image_s / wall_s : 0.0},
      {"receive_share", wall_s > 0 ? receive_s / wall_s : 0.0},
      {"clock_ticks", clock_ticks}};
  if (!hil.is_null()) j["hil"] = hil;
  return j;
}

struct SimProcess::Impl {
  Impl(const SimOptions& o, const json& scenario_json, lcm::LCM* l)
      : opt(o),
        lcm(l),
        world(SceneFileOf(scenario_json)),
        scenario(ParseScenario(scenario_json, world)),
        realized(SetUpWorld(scenario, o.seed, &world)),
        robot(&world, scenario.modules_homed),
        intrinsics(PinholeIntrinsics::Reference()),
        renderer(world.model(), world.CameraId(), intrinsics),
        faults(scenario.faults, o.seed),
        heartbeat(l, "SIM"),
        handler(
            &robot, &heartbeat, [this] { return ProtocolNow(); }, !o.hil_arm.empty(),
            !o.hil_base.empty()) {
    if ((!o.hil_arm.empty() || !o.hil_base.empty()) && o.fast) {
      throw cli::CliError(
          "--hil-arm / --hil-base need --realtime: the drivers on the other end run on the wall "
          "clock");
    }
    if (scenario.hil_faults.any() && o.hil_arm.empty() && o.hil_base.empty()) {
      std::fprintf(stderr,
                   "vsgrasp-sim: warning: the scenario's hil_faults act only with --hil-arm / "
                   "--hil-base\n");
    }
    SetUpHil();
    if (realized.randomized) {
      std::fprintf(stderr, "vsgrasp-sim: randomized (seed %llu): %s\n",
                   static_cast<unsigned long long>(o.seed), realized.ToJson().dump().c_str());
    }
    if (o.view) viewer = std::make_unique<Viewer>(world.model());
    gl.MakeCurrent();
    // Warm-up: llvmpipe compiles its shaders on the first render (hundreds of ms),
    // which would otherwise put every --realtime frame of the first seconds late.
    // The image is discarded; rendering changes no simulation state.
    renderer.Render(world.model(), world.data(), &rgb);
    frame_msg.camera_id = "sim_ee_camera";
    frame_msg.width = rgb.cols;
    frame_msg.height = rgb.rows;
    frame_msg.stride = rgb.cols * 3;
    frame_msg.pixel_format = vsgrasp_lcm::image_t::FORMAT_RGB8;
    frame_msg.size = static_cast<int32_t>(rgb.total() * 3);
    frame_msg.data.assign(static_cast<size_t>(frame_msg.size), 0);
    // From now on the renderer writes each frame straight into the pixels of an
    // encoded CAMERA_IMAGE (a reused buffer), whose utime and seq are then set in
    // place: no copy by the encoder.
    frame_template.resize(static_cast<size_t>(frame_msg.getEncodedSize()));
    frame_msg.encode(frame_template.data(), 0, static_cast<int>(frame_template.size()));
    frame_pixels_offset = frame_template.size() - frame_msg.data.size();
    frame_msg.data.clear();
    CheckFrameHeaderLayout();
    // In hardware-in-the-loop mode a part's commands go to its real driver.
    if (!base_port) {
      lcm->subscribe(channels::kBaseCommand, &CommandHandler::OnBase, &handler);
      subscribed.push_back(channels::kBaseCommand);
    }
    if (!arm_port) {
      lcm->subscribe(channels::kArmCommand, &CommandHandler::OnArm, &handler);
      lcm->subscribe(channels::kGripperCommand, &CommandHandler::OnGripper, &handler);
      subscribed.push_back(channels::kArmCommand);
      subscribed.push_back(channels::kGripperCommand);
    }
    if (!arm_port || !base_port) {
      lcm->subscribe(channels::kEstop, &CommandHandler::OnEstop, &handler);
      subscribed.push_back(channels::kEstop);
    }
    lcm->subscribe(channels::kSimClockAck, &CommandHandler::OnAck, &handler);
    subscribed.push_back(channels::kSimClockAck);
    if (!o.frame_log.empty()) {
      frame_log = std::fopen(o.frame_log.c_str(), "w");
      if (frame_log == nullptr) throw cli::CliError("cannot write --frame-log " + o.frame_log);
      std::fprintf(frame_log,
                   "seq,capture_utime,render_start_utime,render_end_utime,publish_start_utime,"
                   "publish_end_utime\n");
    }
    for (const MarkInfo& m : world.marks()) ids[m.object_body] = m.payload_text.substr(0, 3);
    for (const std::string& b : world.FreeBodies())
      start_z[b] = world.world_T_body_cm(b).translation().z();
  }

  // Protocol time now: simulated us in --fast; in --realtime the wall clock (a
  // command is taken in when it is received).
  int64_t ProtocolNow() const {
    return opt.fast ? static_cast<int64_t>(std::llround(world.time_s() * 1e6))
                    : runtime::WallUtime();
  }
  int64_t UtimeOfSim(int64_t sim_us) const { return opt.fast ? sim_us : wall_start_utime + sim_us; }

  void PublishClock(int64_t tick) {
    vsgrasp_lcm::sim_clock_t clock{};
    clock.utime = tick * kTickUs;
    clock.tick = tick;
    const double wall_s = Seconds(Clock::now() - wall_start);
    clock.real_time_factor = wall_s > 0 ? clock.utime * 1e-6 / wall_s : 0.0;
    lcm->publish(channels::kSimClock, &clock);
  }

  // Heartbeats at 5 Hz of wall time in both modes: the launcher counts 1 s of wall
  // time without one as a lost process, whatever the simulated rate. overruns =
  // late frames (--realtime).
  void HeartbeatNow(int64_t utime) {
    const auto now = Clock::now();
    if (now - last_heartbeat < kWallHeartbeat) return;
    const double dt = Seconds(now - last_heartbeat);
    heartbeat.SetLoopStats(static_cast<double>(tick - heartbeat_tick) / dt,
                           late_frames + frames_skipped);
    heartbeat.Tick(utime, true);
    last_heartbeat = now;
    heartbeat_tick = tick;
  }

  // Whether `tick` (--fast) gets a SIM_CLOCK and the --sync wait: every tick, or
  // with --clock-every MS only tick 0 (the start-up hello), the multiples of MS,
  // the ticks on which state messages or a frame went out (`published`), and
  // the tick after each SIM_GROUND_TRUTH (simulator/README.md, "Sparse
  // SIM_CLOCK"). Which ticks these are depends on simulated time alone, so the
  // choice is the same on every run.
  bool ClockTick(int64_t tick, bool published) const {
    const int every = opt.clock_every_ticks;
    return every <= 0 || tick == 0 || tick % every == 0 || published ||
           tick == ground_truth_tick + 1;
  }

  // Waits for every --sync process to acknowledge `tick`. The first
  // acknowledgement of each process falls under the start-up timeout, during which
  // heartbeats and (for tick 0) SIM_CLOCK are repeated every 100 ms of wall time, so
  // processes started after the simulator's first RUNNING heartbeat find them.
  // Returns false on a timeout (after reporting it).
  bool WaitForAcks(int64_t tick) {
    const auto start = Clock::now();
    auto next_repeat = start + kStartupRepeat;
    for (const std::string& name : opt.sync) {
      while (handler.AckedTick(name) < tick && !runtime::StopRequested()) {
        const bool startup = handler.AckedTick(name) < 0;
        const double timeout_s = startup ? opt.sync_startup_timeout_s : opt.sync_timeout_s;
        const auto now = Clock::now();
        if (Seconds(now - start) > timeout_s) {
          std::string missing;
          for (const std::string& n : opt.sync) {
            if (handler.AckedTick(n) < tick) missing += (missing.empty() ? "'" : ", '") + n + "'";
          }
          if (startup) {
            std::fprintf(stderr,
                         "vsgrasp-sim: error: process '%s' did not acknowledge tick %lld within "
                         "the start-up timeout "
                         "of %.1f s (--sync-startup-timeout; it never acknowledged a tick; still "
                         "missing: %s). Is it "
                         "running on the simulated clock and publishing SIM_CLOCK_ACK as '%s'?\n",
                         name.c_str(), static_cast<long long>(tick), timeout_s, missing.c_str(),
                         name.c_str());
          } else {
            std::fprintf(
                stderr,
                "vsgrasp-sim: error: process '%s' did not acknowledge tick %lld within %.1f s "
                "(--sync-timeout; last acknowledged tick %lld; still missing: %s)\n",
                name.c_str(), static_cast<long long>(tick), timeout_s,
                static_cast<long long>(handler.AckedTick(name)), missing.c_str());
          }
          heartbeat.SetState(vsgrasp_lcm::heartbeat_t::STATE_ERROR, "sync timeout: " + name);
          heartbeat.Tick(UtimeOfSim(tick * kTickUs), true);
          return false;
        }
        if (now >= next_repeat) {
          if (tick == 0) PublishClock(0);
          next_repeat += kStartupRepeat;
        }
        HeartbeatNow(UtimeOfSim(tick * kTickUs));
        if (runtime::HandleFor(*lcm, 1) < 0) {
          std::fprintf(
              stderr, "vsgrasp-sim: error: LCM failed while waiting for --sync acknowledgements\n");
          return false;
        }
      }
    }
    return true;
  }

  void PublishState(int64_t sim_us) {
    const int64_t utime = UtimeOfSim(sim_us);
    const int64_t tick_now = sim_us / kTickUs;
    // CAMERA_INFO first, so a process has the intrinsics before frame 0.
    PublishInfo(sim_us);
    if (tick_now % 10 == 0 && !arm_port) {  // ARM_STATUS, 100 Hz
      vsgrasp_lcm::arm_status_t msg{};
      msg.utime = utime;
      msg.seq = seq_arm++;
      msg.num_modules = 4;
      for (int i = 0; i < 4; ++i) {
        vsgrasp_lcm::arm_module_status_t m{};
        m.module_id = static_cast<int8_t>(kFirstModuleId + i);
        m.position_rad = world.ArmPosition(i);
        m.velocity_rad_s = world.ArmVelocity(i);
        m.current_a = 0;  // not modelled
        m.state = robot.module(i).state();
        m.error_code = static_cast<int32_t>(robot.module(i).error());
        m.brake_active = robot.module(i).brake_active();
        msg.modules.push_back(m);
      }
      lcm->publish(channels::kArmStatus, &msg);
      ++state_messages;
    }
    if (tick_now % 20 == 0 && !base_port) {  // BASE_STATUS, 50 Hz
      vsgrasp_lcm::base_status_t b{};
      b.utime = utime;
      b.seq = seq_base++;
      b.x_m = robot.base().odom_x_m();
      b.y_m = robot.base().odom_y_m();
      b.yaw_rad = robot.base().odom_yaw_rad();
      b.v_m_s = robot.base().track_v_m_s();
      b.w_rad_s = robot.base().track_w_rad_s();
      b.flags = robot.base().flags();
      b.battery_v = 25.2;  // [assumed] a full 24 V pack; not modelled
      const BaseCommandTrace& trace = handler.trace();
      b.last_command_utime = trace.command_utime;
      b.last_command_applied_utime = trace.applied_utime;
      b.last_command_source_image_utime = trace.source_image_utime;
      lcm->publish(channels::kBaseStatus, &b);
      ++state_messages;
    }
    if (tick_now % 20 == 0 && !arm_port) {  // GRIPPER_STATUS, 50 Hz
      vsgrasp_lcm::gripper_status_t g{};
      g.utime = utime;
      g.seq = seq_grip++;
      g.width_m = world.GripperWidth();
      g.velocity_m_s = world.GripperWidthRate();
      g.force_n = robot.gripper().force_estimate_n();
      g.state = robot.gripper().state();
      g.error_code = 0;
      g.object_detected = robot.gripper().object_detected();
      lcm->publish(channels::kGripperStatus, &g);
      ++state_messages;
    }
    if (tick_now % 20 == 0) {  // SIM_GROUND_TRUTH, 50 Hz
      vsgrasp_lcm::ground_truth_t gt{};
      gt.utime = utime;
      gt.world_T_base = runtime::PoseFromTransform(world.world_T_base_cm(), 100.0);
      gt.world_T_ee = runtime::PoseFromTransform(world.world_T_ee_cm(), 100.0);
      gt.world_T_camera = runtime::PoseFromTransform(world.world_T_cam_cm(), 100.0);
      for (int i = 0; i < 3; ++i) gt.q[i] = 0.0;
      for (int i = 0; i < 3; ++i) gt.q[3 + i] = world.ArmPosition(1 + i);
      gt.gripper_width_m = world.GripperWidth();
      for (const std::string& body : world.FreeBodies()) {
        vsgrasp_lcm::object_state_t o{};
        o.id = ids.count(body) ? ids[body] : body;
        o.world_T_object = runtime::PoseFromTransform(world.world_T_object_bottom_cm(body), 100.0);
        bool has_mark = false;
        for (const MarkInfo& m : world.marks()) has_mark = has_mark || m.object_body == body;
        // Objects without a mark: their own frame.
        o.world_T_mark = has_mark ? runtime::PoseFromTransform(world.world_T_mark_cm(body), 100.0)
                                  : o.world_T_object;
        o.held = world.IsHeld(body) && !world.TouchesOtherThanJaws(body);
        o.lift_m = (world.world_T_body_cm(body).translation().z() - start_z[body]) / 100.0;
        gt.objects.push_back(o);
      }
      gt.num_objects = static_cast<int32_t>(gt.objects.size());
      lcm->publish(channels::kSimGroundTruth, &gt);
      ++state_messages;
      ground_truth_tick = tick_now;
    }
    // --realtime captured and published its frames before the state (Run).
    if (opt.fast) CaptureAndPublishFrames(sim_us);
  }

  // CAMERA_IMAGE at 30 Hz: frame n is captured at n / 30 s (the tick it falls
  // in), then every queued frame due is published.
  void CaptureAndPublishFrames(int64_t sim_us) {
    const int64_t frame_us = (frames * kFramePeriodNumUs + kFrameRateHz - 1) / kFrameRateHz;
    if (sim_us >= frame_us) CaptureFrame(frames++, sim_us);
    const auto p0 = Clock::now();
    PublishPending(sim_us);
    image_s += Seconds(Clock::now() - p0);
  }

  // Frame n, due at this tick: rendered, then dropped or queued by the faults.
  void CaptureFrame(int64_t n, int64_t sim_us) {
    const int64_t utime = UtimeOfSim(sim_us);
    const int64_t frame_us = (n * kFramePeriodNumUs + kFrameRateHz - 1) / kFrameRateHz;
    // --realtime, more than a frame period behind the wall clock (the machine cannot
    // keep up): skip this frame, as a camera whose host is too slow loses frames,
    // rather than let the delay of every later frame grow.
    if (!opt.fast &&
        Seconds(Clock::now() - wall_start) * 1e6 - frame_us > kFramePeriodNumUs / kFrameRateHz) {
      faults.NextFrameDropped(n);  // keeps the fault streams aligned with the frame count
      ++frames_skipped;
      return;
    }
    // The frame is rendered into the pixels of an encoded message (a reused
    // buffer: 921,600 bytes a frame, 30 to 200 times a second, never copied).
    std::vector<uint8_t> bytes = TakeBuffer();
    rgb = cv::Mat(frame_msg.height, frame_msg.width, CV_8UC3, bytes.data() + frame_pixels_offset);
    const int64_t render_start_utime = runtime::WallUtime();
    const auto r0 = Clock::now();
    renderer.Render(world.model(), world.data(), &rgb);
    const auto r1 = Clock::now();
    const int64_t render_end_utime = runtime::WallUtime();
    render_s += Seconds(r1 - r0);
    rendered_any = true;
    VSGRASP_DEMAND(rgb.data == bytes.data() + frame_pixels_offset);  // rendered in place
    const bool dropped = faults.NextFrameDropped(n);
    if (!dropped) {
      faults.AddNoise(&rgb);
      SetFrameHeader(&bytes, utime,
                     n);  // seq: the source's frame counter; a dropped frame leaves a gap
      pending.push_back({sim_us + faults.publish_delay_us(), std::move(bytes), n, utime,
                         render_start_utime, render_end_utime});
    } else {
      // Its pixels stay rgb's (the viewer's and the digest's last image) until
      // the buffer is reused.
      free_buffers.push_back(std::move(bytes));
    }
    image_s += Seconds(Clock::now() - r1);
  }

  // A buffer holding an encoded CAMERA_IMAGE of this camera: a published one, or
  // a copy of the template.
  std::vector<uint8_t> TakeBuffer() {
    if (free_buffers.empty()) return frame_template;
    std::vector<uint8_t> b = std::move(free_buffers.back());
    free_buffers.pop_back();
    return b;
  }

  // utime and seq are image_t's first two fields: big-endian int64s after LCM's
  // 8-byte fingerprint (CheckFrameHeaderLayout verifies that at start-up).
  static void SetFrameHeader(std::vector<uint8_t>* bytes, int64_t utime, int64_t seq) {
    __int64_t_encode_array(bytes->data(), 8, 8, &utime, 1);
    __int64_t_encode_array(bytes->data(), 16, 8, &seq, 1);
  }

  void CheckFrameHeaderLayout() const {
    std::vector<uint8_t> bytes = frame_template;
    SetFrameHeader(&bytes, 0x0123456789abcdefLL, 0x7edcba9876543210LL);
    bytes[frame_pixels_offset] = 0x5a;
    vsgrasp_lcm::image_t decoded;
    VSGRASP_DEMAND(decoded.decode(bytes.data(), 0, static_cast<int>(bytes.size())) ==
                   static_cast<int>(bytes.size()));
    VSGRASP_DEMAND(decoded.utime == 0x0123456789abcdefLL && decoded.seq == 0x7edcba9876543210LL);
    VSGRASP_DEMAND(decoded.size == frame_msg.size && decoded.data[0] == 0x5a &&
                   decoded.width == frame_msg.width);
  }

  void PublishPending(int64_t sim_us) {
    for (size_t i = 0; i < pending.size();) {
      if (pending[i].publish_at_us <= sim_us) {
        const std::vector<uint8_t>& bytes = pending[i].bytes;
        const int64_t publish_start_utime = runtime::WallUtime();
        lcm->publish(channels::kCameraImage, bytes.data(), static_cast<unsigned int>(bytes.size()));
        ++state_messages;
        if (frame_log != nullptr) {
          const PendingImage& f = pending[i];
          std::fprintf(frame_log, "%lld,%lld,%lld,%lld,%lld,%lld\n", static_cast<long long>(f.seq),
                       static_cast<long long>(f.capture_utime),
                       static_cast<long long>(f.render_start_utime),
                       static_cast<long long>(f.render_end_utime),
                       static_cast<long long>(publish_start_utime),
                       static_cast<long long>(runtime::WallUtime()));
        }
        ++frames_published;
        if (!opt.fast) {
          // Lateness against the wall schedule of this run (see SimSummary).
          const double delay_ms =
              Seconds(Clock::now() - wall_start) * 1e3 - pending[i].publish_at_us * 1e-3;
          delays_ms.push_back(delay_ms);
          if (delay_ms > 1e3 / kFrameRateHz + opt.late_frame_margin_s * 1e3) ++late_frames;
        }
        free_buffers.push_back(std::move(pending[i].bytes));
        pending.erase(pending.begin() + static_cast<long>(i));
      } else {
        ++i;
      }
    }
  }

  void PublishInfo(int64_t sim_us) {
    const int64_t utime = UtimeOfSim(sim_us);
    if ((sim_us / kTickUs) % 1000 == 0) {  // CAMERA_INFO, 1 Hz
      vsgrasp_lcm::camera_info_t info{};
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
      ++state_messages;
    }
  }

  void MaybeView() {
    if (!viewer) return;
    const auto now = Clock::now();
    if (now - last_view < kViewPeriod) return;
    last_view = now;
    if (!viewer->Draw(world.model(), world.data(), rendered_any ? rgb : cv::Mat()))
      runtime::RequestStop();
    gl.MakeCurrent();
  }

  ~Impl() {
    if (frame_log != nullptr) std::fclose(frame_log);
  }

  SimSummary Run() {
    SimSummary summary;
    wall_start = Clock::now();
    wall_start_utime = runtime::WallUtime();
    last_heartbeat = wall_start - kWallHeartbeat;
    const int64_t end_us =
        opt.duration_s > 0 ? static_cast<int64_t>(std::llround(opt.duration_s * 1e6)) : -1;
    heartbeat.SetState(
        vsgrasp_lcm::heartbeat_t::STATE_RUNNING,
        opt.sync.empty() ? "" : "waiting for the first SIM_CLOCK_ACK of every --sync process");
    bool synced_once = opt.sync.empty();

    // The tick order (simulator/README.md, "Time and the --sync handshake"):
    //   tick 0: SIM_CLOCK 0 (the start-up hello); wait for acks; state at t = 0.
    //   tick N >= 1: physics to t_N; faults due at t_N; state stamped t_N;
    //                SIM_CLOCK N; wait for acks of N.
    // Commands received while waiting for the acks of tick N are applied at t_N,
    // before the physics steps past it.
    for (tick = 0; !runtime::StopRequested(); ++tick) {
      const int64_t sim_us = tick * kTickUs;
      if (end_us >= 0 && sim_us >= end_us) break;
      if (opt.fast) {
        const double t = sim_us * 1e-6;
        const auto s0 = Clock::now();
        while (world.time_s() < t - 1e-9) robot.Step();
        physics_s += Seconds(Clock::now() - s0);
        InjectFaults(t);
        const int64_t messages_before = state_messages;
        if (tick > 0) PublishState(sim_us);
        if (ClockTick(tick, state_messages != messages_before)) {
          PublishClock(tick);
          ++clock_ticks;
          if (!WaitForAcks(tick)) {
            summary.exit_code = 4;
            break;
          }
        }
        if (!synced_once) {
          synced_once = true;
          heartbeat.SetState(vsgrasp_lcm::heartbeat_t::STATE_RUNNING);
        }
        const auto d0 = Clock::now();
        runtime::DrainLcm(*lcm);
        receive_s += Seconds(Clock::now() - d0);
        if (tick == 0) PublishState(sim_us);
        HeartbeatNow(sim_us);
      } else {
        // Real time: sleep until this tick's wall time, handling messages meanwhile,
        // then step the physics up to it and publish.
        const auto due = wall_start + std::chrono::microseconds(sim_us);
        GuardOverload();
        const auto wait_start = Clock::now();
        while (Clock::now() < due && !runtime::StopRequested()) {
          const int ms = static_cast<int>(
              std::chrono::duration_cast<std::chrono::milliseconds>(due - Clock::now()).count());
          if (ms > 0) {
            runtime::HandleFor(*lcm, ms);
          } else {
            std::this_thread::sleep_until(due);
          }
        }
        guard_wait_s += Seconds(Clock::now() - wait_start);
        runtime::DrainLcm(*lcm);
        const double t = sim_us * 1e-6;
        const auto s0 = Clock::now();
        while (world.time_s() < t - 1e-9) robot.Step();
        physics_s += Seconds(Clock::now() - s0);
        InjectFaults(t);
        ServeHil(t);
        // The frame first: its render starts at the capture instant, not after
        // the tick's state messages (whose sends wake the controller and the
        // harness, above this loop's priority); a frame tick's state then
        // follows the frame, as the following ticks' state waits anyway while
        // the render holds the loop. --fast keeps its order, state then frame,
        // and so its images and digest. (A drawing thread, which would not hold
        // the loop, is not used: it makes the render itself slower,
        // tools/latency/README.md.)
        CaptureAndPublishFrames(sim_us);
        PublishState(sim_us);
        HeartbeatNow(UtimeOfSim(sim_us));
      }
      MaybeView();
    }

    heartbeat.SetState(summary.exit_code == 0 ? vsgrasp_lcm::heartbeat_t::STATE_STOPPING
                                              : vsgrasp_lcm::heartbeat_t::STATE_ERROR,
                       summary.exit_code == 0 ? "" : "sync timeout");
    heartbeat.Tick(opt.fast ? tick * kTickUs : runtime::WallUtime(), true);
    if (frame_log != nullptr) std::fflush(frame_log);
    summary.wall_s = Seconds(Clock::now() - wall_start);
    summary.sim_s = world.time_s();
    summary.ticks = tick;
    summary.clock_ticks = clock_ticks;
    summary.frames = frames;
    summary.frames_published = frames_published;
    summary.frames_dropped = faults.dropped();
    summary.late_frames = late_frames;
    summary.frames_skipped = frames_skipped;
    summary.frame_delay_ms_p50 = Percentile(delays_ms, 0.5);
    summary.frame_delay_ms_p99 = Percentile(delays_ms, 0.99);
    summary.frame_delay_ms_max = Percentile(delays_ms, 1.0);
    summary.render_s = render_s;
    summary.physics_s = physics_s;
    summary.image_s = image_s;
    summary.receive_s = receive_s;
    summary.rt_overload_fallback = rt_fallen_back;
    // A digest of the final physical state and the last image, so runs can be
    // compared bit for bit (FNV-1a).
    uint64_t digest = 1469598103934665603ull;
    auto mix = [&digest](const void* p, size_t n) {
      for (size_t i = 0; i < n; ++i)
        digest = (digest ^ static_cast<const uint8_t*>(p)[i]) * 1099511628211ull;
    };
    mix(world.data()->qpos, sizeof(mjtNum) * world.model()->nq);
    mix(world.data()->qvel, sizeof(mjtNum) * world.model()->nv);
    if (rendered_any) mix(rgb.data, rgb.total() * rgb.elemSize());
    summary.digest = digest;
    summary.hil = HilSummary();
    return summary;
  }

  // --realtime at SCHED_FIFO: the loop must sleep most of the time. Each second
  // of wall time, the share it did not spend waiting for its next tick; over
  // opt.rt_overload_busy_fraction three seconds in a row, back to normal
  // priority (SimOptions).
  void GuardOverload() {
    if (opt.rt_overload_busy_fraction <= 0 || rt_fallen_back) return;
    const auto now = Clock::now();
    if (guard_window_start == Clock::time_point()) {
      guard_window_start = now;
      return;
    }
    const double window_s = Seconds(now - guard_window_start);
    if (window_s < 1.0) return;
    const double busy = 1.0 - guard_wait_s / window_s;
    busy_windows = busy > opt.rt_overload_busy_fraction ? busy_windows + 1 : 0;
    guard_window_start = now;
    guard_wait_s = 0;
    if (busy_windows < 3) return;
    rt_fallen_back = true;
    const int lowered = runtime::LowerThreadsToNormal();
    std::fprintf(stderr,
                 "vsgrasp-sim: warning: the loop was busy %.0f %% of the last 3 s (over %.0f %%): "
                 "too slow for real "
                 "time at SCHED_FIFO; %d threads back to normal priority\n",
                 100 * busy, 100 * opt.rt_overload_busy_fraction, lowered);
  }

  // --hil-arm / --hil-base: opens the lines and builds the wire's models.
  void SetUpHil() {
    if (opt.hil_arm.empty() && opt.hil_base.empty()) return;
    hil_faults = std::make_unique<HilWireFaults>(scenario.hil_faults, opt.seed);
    try {
      if (!opt.hil_arm.empty()) arm_port = std::make_unique<HilPort>(opt.hil_arm, "--hil-arm");
      if (!opt.hil_base.empty()) base_port = std::make_unique<HilPort>(opt.hil_base, "--hil-base");
    } catch (const HilPortError& e) {
      throw cli::CliError(e.what());
    }
    if (arm_port) {
      m5_bus = std::make_unique<HilM5Bus>(
          std::array<PowercubeModule*, 4>{&robot.module(0), &robot.module(1), &robot.module(2),
                                          &robot.module(3)},
          &robot.gripper(), HilM5Options{}, hil_faults.get());
      std::fprintf(stderr, "vsgrasp-sim: --hil-arm: SLCAN adapter and M5 modules on %s -> %s\n",
                   arm_port->link_path().c_str(), arm_port->slave_path().c_str());
    }
    if (base_port) {
      arcos_robot =
          std::make_unique<HilArcosRobot>(&robot.base(), HilArcosOptions{}, hil_faults.get());
      std::fprintf(stderr, "vsgrasp-sim: --hil-base: ARCOS robot on %s -> %s\n",
                   base_port->link_path().c_str(), base_port->slave_path().c_str());
    }
  }

  // One tick of the hardware-in-the-loop lines at simulated time t: what the
  // drivers sent since the last tick is taken in now and answered now
  // (hil_m5_bus.h: a module answers well inside a tick). Malformed input counts
  // in the heartbeat's errors.
  void ServeHil(double t) {
    uint8_t buffer[4096];
    if (m5_bus) {
      for (int i = 0; i < 4; ++i)
        m5_bus->SetMeasured(i, {world.ArmPosition(i), world.ArmVelocity(i), 0.0});
      m5_bus->SetMeasured(4, {world.GripperWidth(), world.GripperWidthRate(),
                              m5_bus->GripperCurrentA(robot.gripper().force_estimate_n())});
      hil_out.clear();
      for (size_t n; (n = arm_port->ReadAvailable(buffer, sizeof buffer)) > 0;)
        m5_bus->Receive(buffer, n, t, &hil_out);
      m5_bus->Tick(t);
      arm_port->WriteOrDrop(hil_out);
      const HilM5Stats& s = m5_bus->stats();
      CountHilErrors(s.adapter_refusals + s.not_requests + s.rejected, &arm_errors_seen);
    }
    if (arcos_robot) {
      hil_out.clear();
      for (size_t n; (n = base_port->ReadAvailable(buffer, sizeof buffer)) > 0;)
        arcos_robot->Receive(buffer, n, t, &hil_out);
      arcos_robot->Tick(t, &hil_out);
      base_port->WriteOrDrop(hil_out);
      const arcos::StreamErrors& e = arcos_robot->parser_errors();
      CountHilErrors(
          static_cast<int64_t>(e.bad_checksum + e.bad_count) + arcos_robot->stats().bad_commands,
          &base_errors_seen);
    }
  }

  void CountHilErrors(int64_t total, int64_t* seen) {
    for (; *seen < total; ++*seen) heartbeat.CountError();
  }

  json HilSummary() const {
    if (!m5_bus && !arcos_robot) return json();
    json j = json::object();
    if (m5_bus) {
      const HilM5Stats& s = m5_bus->stats();
      j["arm"] = {{"host_lines", s.host_lines},
                  {"adapter_refusals", s.adapter_refusals},
                  {"frames", s.frames},
                  {"dropped_requests", s.dropped_requests},
                  {"not_requests", s.not_requests},
                  {"unanswered", s.unanswered},
                  {"replies", s.replies},
                  {"dropped_replies", s.dropped_replies},
                  {"rejected", s.rejected},
                  {"unsupported", s.unsupported},
                  {"ignored_writes", s.ignored_writes},
                  {"start_moves", s.start_moves},
                  {"watchdog_expiries", s.watchdog_expiries},
                  {"bytes_dropped", arm_port->dropped_bytes()}};
    }
    if (arcos_robot) {
      const HilArcosStats& s = arcos_robot->stats();
      const arcos::StreamErrors& e = arcos_robot->parser_errors();
      j["base"] = {{"stage", ToString(arcos_robot->stage())},
                   {"packets", s.packets},
                   {"bad_checksum", e.bad_checksum},
                   {"bad_count", e.bad_count},
                   {"skipped_bytes", e.skipped_bytes},
                   {"bad_commands", s.bad_commands},
                   {"out_of_sequence", s.out_of_sequence},
                   {"ignored_closed", s.ignored_closed},
                   {"sips", s.sips},
                   {"corrupted_sent", s.corrupted_sent},
                   {"garbage_bytes_sent", s.garbage_bytes_sent},
                   {"watchdog_stops", s.watchdog_stops},
                   {"bytes_dropped", base_port->dropped_bytes()}};
    }
    return j;
  }

  void InjectFaults(double t) {
    const FaultConfig& f = scenario.faults;
    if (!error_injected && f.error_module_id > 0 && t >= f.error_time_s - 1e-9) {
      robot.module(f.error_module_id - kFirstModuleId).InjectError();
      error_injected = true;
    }
  }

  SimOptions opt;
  lcm::LCM* lcm;
  World world;
  Scenario scenario;
  RealizedScenario realized;
  RobotSim robot;
  HeadlessGlContext gl;  // before the renderer, which needs it current
  PinholeIntrinsics intrinsics;
  CameraRenderer renderer;
  CameraFaults faults;
  runtime::HeartbeatPublisher heartbeat;
  CommandHandler handler;
  std::unique_ptr<Viewer> viewer;
  // --hil-arm / --hil-base (SetUpHil); null when off.
  std::unique_ptr<HilWireFaults> hil_faults;
  std::unique_ptr<HilPort> arm_port, base_port;
  std::unique_ptr<HilM5Bus> m5_bus;
  std::unique_ptr<HilArcosRobot> arcos_robot;
  std::string hil_out;  // this tick's bytes to a driver
  int64_t arm_errors_seen = 0, base_errors_seen = 0;

  std::vector<std::string> subscribed;
  std::map<std::string, std::string> ids;
  std::map<std::string, double> start_z;
  Clock::time_point wall_start, last_heartbeat, last_view;
  int64_t wall_start_utime = 0;
  int64_t tick = 0, heartbeat_tick = 0, frames = 0, frames_published = 0, frames_skipped = 0,
          late_frames = 0;
  // --clock-every: state messages and frames published so far, and the tick of
  // the latest SIM_GROUND_TRUTH (which tick is a clock tick: ClockTick).
  int64_t state_messages = 0, ground_truth_tick = -1, clock_ticks = 0;
  int64_t seq_base = 0, seq_arm = 0, seq_grip = 0;
  double render_s = 0, physics_s = 0, image_s = 0, receive_s = 0;
  bool error_injected = false;
  Clock::time_point guard_window_start{};  // GuardOverload's current second
  double guard_wait_s = 0;                 // waited for ticks in it
  int busy_windows = 0;                    // consecutive seconds over the limit
  bool rt_fallen_back = false;
  vsgrasp_lcm::image_t frame_msg{};     // the frames' fields (its data are empty)
  std::vector<uint8_t> frame_template;  // frame_msg encoded with black pixels
  size_t frame_pixels_offset = 0;       // where the pixels start in an encoded frame
  cv::Mat rgb;                          // the last frame: a header on a buffer's pixels
  bool rendered_any = false;
  struct PendingImage {
    int64_t publish_at_us;
    std::vector<uint8_t> bytes;                                        // the encoded image_t
    int64_t seq, capture_utime, render_start_utime, render_end_utime;  // for --frame-log
  };
  std::FILE* frame_log = nullptr;
  std::vector<PendingImage> pending;
  std::vector<std::vector<uint8_t>> free_buffers;  // published ones, for reuse
  std::vector<double> delays_ms;
};

SimProcess::SimProcess(const SimOptions& options, const json& scenario, lcm::LCM* lcm)
    : impl_(std::make_unique<Impl>(options, scenario, lcm)) {}
SimProcess::~SimProcess() = default;
SimSummary SimProcess::Run() { return impl_->Run(); }
const RealizedScenario& SimProcess::realized() const { return impl_->realized; }
const std::vector<std::string>& SimProcess::subscribed_channels() const {
  return impl_->subscribed;
}

}  // namespace vsgrasp::sim
