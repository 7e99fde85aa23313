#include "drivers/arm/arm_driver_process.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <thread>

#include "common/runtime/runtime.h"
#include "drivers/arm/arm_driver.h"
#include "drivers/arm/bus_io.h"
#include "drivers/arm/bus_scheduler.h"
#include "lcmtypes/channels.h"

namespace vsgrasp::arm_driver {
namespace {
using Steady = std::chrono::steady_clock;
using vsgrasp_lcm::heartbeat_t;
}  // namespace

struct ArmDriverProcess::Impl {
  Impl(const ArmDriverProcessOptions& o, lcm::LCM* l, CanBus* b)
      : opt(o), lcm(l), bus(b), heartbeat(l, "ARM_DRIVER") {}

  void OnArm(const lcm::ReceiveBuffer*, const std::string&, const vsgrasp_lcm::arm_command_t* msg) {
    driver->OnArmCommand(*msg, runtime::WallUtime());
    Count();
  }
  void OnGripper(const lcm::ReceiveBuffer*, const std::string&,
                 const vsgrasp_lcm::gripper_command_t* msg) {
    driver->OnGripperCommand(*msg, runtime::WallUtime());
    Count();
  }
  void OnEstop(const lcm::ReceiveBuffer*, const std::string&, const vsgrasp_lcm::estop_t* msg) {
    if (msg->engaged != (driver ? driver->estop_engaged() : estop_before_start)) {
      std::fprintf(stderr, "vsgrasp-arm-driver: e-stop %s by '%s': %s\n",
                   msg->engaged ? "engaged" : "released", msg->source.c_str(),
                   msg->engaged ? "halting every module" : "modules stay halted until RESET");
    }
    if (!driver) {  // still starting: remembered, applied once the driver exists
      estop_before_start = msg->engaged;
      return;
    }
    driver->OnEstop(*msg);
  }
  // Brings the heartbeat's error count to the driver's refused commands plus its
  // communication losses (a command refused inside a cycle counts too), and logs the
  // newest refusal once.
  void Count() {
    if (driver->rejected() > logged_rejections) {
      std::fprintf(stderr, "vsgrasp-arm-driver: refused: %s\n", driver->last_rejection().c_str());
      logged_rejections = driver->rejected();
    }
    for (; counted < driver->rejected() + driver->comm_errors(); ++counted) heartbeat.CountError();
  }

  ArmDriverProcessOptions opt;
  lcm::LCM* lcm;
  CanBus* bus;
  runtime::HeartbeatPublisher heartbeat;
  std::unique_ptr<ArmDriver> driver;
  int64_t counted = 0;              // errors reported in the heartbeat
  int64_t logged_rejections = 0;    // refusals logged
  bool estop_before_start = false;  // an ESTOP heard during start-up
};

ArmDriverProcess::ArmDriverProcess(const ArmDriverProcessOptions& options, lcm::LCM* lcm,
                                   CanBus* bus)
    : impl_(std::make_unique<Impl>(options, lcm, bus)) {}
ArmDriverProcess::~ArmDriverProcess() = default;

ArmDriverRunSummary ArmDriverProcess::Run() {
  Impl& s = *impl_;
  ArmDriverRunSummary summary;
  const ArmDriverSettings& cfg = s.opt.settings;
  s.heartbeat.SetState(heartbeat_t::STATE_STARTING, "reading the modules");
  s.heartbeat.Tick(runtime::WallUtime(), true);
  // ESTOP from the start: one engaged during start-up is not lost (it is sent only a
  // few times).
  s.lcm->subscribe(channels::kEstop, &Impl::OnEstop, &s);
  std::vector<int> ids = cfg.arm_module_ids;
  if (cfg.gripper_module_id != 0) ids.push_back(cfg.gripper_module_id);
  std::vector<ModuleInfo> modules;
  std::vector<int> unhomed;
  try {
    modules = RunStartup(s.bus, ids, cfg.startup_timeout_s, cfg.startup_retry_s, &unhomed);
  } catch (const StartupError& e) {
    summary.exit_code = 1;
    summary.message = e.what();
    s.heartbeat.SetState(heartbeat_t::STATE_ERROR, summary.message);
    s.heartbeat.Tick(runtime::WallUtime(), true);
    return summary;
  }
  for (const ModuleInfo& m : modules) {
    std::fprintf(stderr,
                 "vsgrasp-arm-driver: module %d: version 0x%04X, position [%g, %g], max velocity "
                 "%g, max acceleration %g, at %g\n",
                 m.id, m.version, m.limits.min_position, m.limits.max_position,
                 m.limits.max_velocity, m.limits.max_acceleration, m.position);
  }
  std::string unhomed_text;
  for (int id : unhomed) unhomed_text += (unhomed_text.empty() ? "" : ", ") + std::to_string(id);
  if (!unhomed.empty()) {
    std::fprintf(
        stderr, "vsgrasp-arm-driver: not homed: module(s) %s (send MODE_HOME before moving them)\n",
        unhomed_text.c_str());
  }
  // The bus budget of the worst cycle at this rate and bit rate (bus_scheduler.h).
  const CycleBudget worst = BudgetOf(
      WorstCaseCycle(static_cast<int>(cfg.arm_module_ids.size()), cfg.gripper_module_id != 0),
      s.opt.rate_hz, cfg.bitrate_bps);
  if (worst.wire_time_s > std::min(cfg.reply_window_s, 0.8 / s.opt.rate_hz) || worst.load > 0.5) {
    std::fprintf(stderr,
                 "vsgrasp-arm-driver: warning: the worst cycle takes %.1f ms on the wire at %d "
                 "bit/s (%.0f %% of the bus at %g Hz), more than the %.1f ms reply window or half "
                 "the bus: replies will come late (use 1 Mbit/s or a lower --rate)\n",
                 worst.wire_time_s * 1e3, cfg.bitrate_bps, worst.load * 100, s.opt.rate_hz,
                 std::min(cfg.reply_window_s, 0.8 / s.opt.rate_hz) * 1e3);
  }
  s.driver = std::make_unique<ArmDriver>(s.bus, cfg, modules, s.opt.rate_hz);
  s.lcm->subscribe(channels::kArmCommand, &Impl::OnArm, &s);
  s.lcm->subscribe(channels::kGripperCommand, &Impl::OnGripper, &s);
  if (s.estop_before_start) {
    vsgrasp_lcm::estop_t engaged{};
    engaged.engaged = true;
    s.driver->OnEstop(engaged);
  }

  const auto period = std::chrono::duration_cast<Steady::duration>(
      std::chrono::duration<double>(1.0 / s.opt.rate_hz));
  const auto reply_window = std::chrono::duration_cast<Steady::duration>(
      std::chrono::duration<double>(std::min(cfg.reply_window_s, 0.8 / s.opt.rate_hz)));
  const int gripper_every = std::max(1, static_cast<int>(std::lround(s.opt.rate_hz / 50.0)));
  const auto start = Steady::now();
  auto next = start;
  int64_t rate_cycles = 0;
  auto rate_start = start;
  while (!stop_ && !runtime::StopRequested()) {
    if (s.opt.duration_s > 0 &&
        std::chrono::duration<double>(Steady::now() - start).count() >= s.opt.duration_s)
      break;
    if (runtime::DrainLcm(*s.lcm) < 0) {
      summary.exit_code = 3;
      summary.message = "LCM failed";
      break;
    }
    const int64_t now = runtime::WallUtime();
    s.driver->Cycle(now, Steady::now() + reply_window);
    const int64_t status_utime = runtime::WallUtime();
    const vsgrasp_lcm::arm_status_t arm = s.driver->ArmStatus(status_utime);
    s.lcm->publish(channels::kArmStatus, &arm);
    if (s.driver->has_gripper() && summary.cycles % gripper_every == 0) {
      const vsgrasp_lcm::gripper_status_t g = s.driver->GripperStatus(status_utime);
      s.lcm->publish(channels::kGripperStatus, &g);
    }
    s.Count();
    ++summary.cycles;
    ++rate_cycles;
    const std::vector<int> lost = s.driver->comm_lost_ids();
    if (lost.empty()) {
      s.heartbeat.SetState(heartbeat_t::STATE_RUNNING,
                           unhomed.empty() ? "" : "not homed at start-up: " + unhomed_text);
    } else {
      std::string text;
      for (int id : lost) text += (text.empty() ? "" : ", ") + std::to_string(id);
      s.heartbeat.SetState(heartbeat_t::STATE_DEGRADED, "no answer from module(s) " + text);
    }
    const auto wall = Steady::now();
    const double rate_dt = std::chrono::duration<double>(wall - rate_start).count();
    if (rate_dt >= 1.0) {
      s.heartbeat.SetLoopStats(rate_cycles / rate_dt, summary.overruns);
      rate_cycles = 0;
      rate_start = wall;
    }
    s.heartbeat.Tick(status_utime);
    next += period;
    if (Steady::now() > next) {
      ++summary.overruns;
      next = Steady::now();  // behind: start the grid again rather than bursting
    } else {
      std::this_thread::sleep_until(next);
    }
  }
  // Stopped (SIGTERM from the launcher or systemd, Stop(), --duration): HALT
  // every module and the gripper before leaving, as the e-stop does, so that
  // no ramp or step runs on without its driver. After an LCM failure the bus
  // still works, so this holds there too.
  {
    vsgrasp_lcm::estop_t halt{};
    halt.engaged = true;
    halt.source = "vsgrasp-arm-driver";
    halt.reason = "driver stopping";
    s.driver->OnEstop(halt);
    s.driver->Cycle(runtime::WallUtime(), Steady::now() + reply_window);
  }
  summary.rejected = s.driver->rejected();
  summary.comm_errors = s.driver->comm_errors();
  s.heartbeat.SetState(heartbeat_t::STATE_STOPPING);
  s.heartbeat.Tick(runtime::WallUtime(), true);
  return summary;
}

}  // namespace vsgrasp::arm_driver
