#pragma once

// Scenario files of vsgrasp-sim: objects and their poses, the robot's start,
// lighting, track slip, fault injection, and randomization ranges. JSON (YAML is
// not read). Every key is checked and an
// unknown key is an error, so a typo never silently changes nothing; the format is
// documented in simulator/README.md and exercised by simulator/scenarios/*.json.
//
// Randomization is seeded by --seed and deterministic: the draws come from
// std::mt19937_64 (whose output sequence the C++ standard fixes) through
// std::seed_seq (also fixed) and a hand-written 53-bit uniform, because
// std::uniform_real_distribution is implementation-defined and would make the same
// seed give other scenes with another standard library.

#include <Eigen/Geometry>
#include <array>
#include <cstdint>
#include <map>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "simulator/hil_faults.h"
#include "simulator/world.h"

namespace vsgrasp::sim {

/// A closed interval [lo, hi] to draw from uniformly; `set` false when absent.
struct Range {
  double lo = 0, hi = 0;
  bool set = false;
};

/// "randomize": {...}. Start-pose keys need a target. Angles in degrees on the file.
struct RandomizeSpec {
  /// Objects (with a mark) to choose the target from, uniformly; empty = no
  /// randomized start pose.
  std::vector<std::string> targets;
  Range distance_m;   // horizontal, base frame origin to the mark centre
  Range bearing_deg;  // where the robot stands, about the mark's outward normal
  Range heading_deg;  // robot yaw relative to facing the mark squarely
  Range lighting_scale;
  Range slip_longitudinal, slip_yaw;
  bool any() const {
    return !targets.empty() || lighting_scale.set || slip_longitudinal.set || slip_yaw.set;
  }
};

/// "faults": {...}. Times and latencies are simulated seconds.
struct FaultConfig {
  double image_noise_std = 0;      // grey levels, Gaussian, per channel
  int drop_every_nth_frame = 0;    // 0: none; else frames n with (n + 1) % N == 0
  double drop_frame_fraction = 0;  // each frame also dropped with this probability
  double added_latency_s = 0;      // images published this long after capture
  int error_module_id = 0;         // M5 id 1..4 of a module put in error ...
  double error_time_s = -1;        // ... at this simulated time
};

struct Scenario {
  bool robot_start_given = false;
  BasePose2d robot_start;
  std::array<double, 4> arm_start = {0.0, 0.0, 0.0, 0.0};  // rad, M5 ids 1..4
  bool modules_homed = true;
  bool light_scale_given = false;
  double light_scale = 1.0;
  double slip_long = -1, slip_yaw = -1;                               // < 0: the model's defaults
  std::map<std::string, std::pair<Eigen::Vector3d, double>> objects;  // body -> (p_m, yaw_rad)
  FaultConfig faults;
  /// "hil_faults": {...}: faults at the wire of the hardware-in-the-loop mode
  /// (hil_faults.h); without --hil-arm / --hil-base they have nothing to act on.
  HilFaultConfig hil_faults;
  RandomizeSpec randomize;
  /// "camera": {"antialias_samples": N}: the offscreen multisampling (MuJoCo's
  /// offsamples; home.xml has 0). 4 smooths edges at about half again the render
  /// time on llvmpipe; -1 keeps the model's.
  int antialias_samples = -1;
};

/// What the randomization drew (for the stderr report and for tests).
struct RealizedScenario {
  bool randomized = false;
  std::string target;  // empty when the start pose was not randomized
  double distance_m = 0, bearing_deg = 0, heading_deg = 0;
  BasePose2d robot_start;
  double light_scale = 1.0;
  double slip_long = 0, slip_yaw = 0;
  int draws = 0;  // start poses drawn until one was free and had a clear view
  nlohmann::json ToJson() const;
};

/// Reads a JSON file. Throws cli::CliError naming the file (missing, not JSON).
nlohmann::json ReadScenarioJson(const std::string& path);

/// The model file a scenario runs in: "scene": NAME names a file of
/// simulator/models/ (e.g. "calibration.xml", a board for
/// vsgrasp-calibrate-handeye); without it, World::DefaultSceneFile(). Read before
/// the World is built, so it cannot go through ParseScenario. Throws
/// cli::CliError for a name that is not a plain *.xml file name there.
std::string SceneFileOf(const nlohmann::json& scenario);

/// Validates `j` against the scene of `world` (object names, arm limits). Throws
/// cli::CliError with the offending key's path ("faults.module_error.module_id ...").
Scenario ParseScenario(const nlohmann::json& j, const World& world);

/// Sets the world up: object poses, then the randomization (drawn from `seed`),
/// then robot start, arm, lighting and slip. A randomized start pose is redrawn
/// until the robot touches nothing but the floor, the mark is in plain view
/// (a ray from the mark to the robot hits nothing first) and the base can turn
/// in place there (free at every 10 deg of yaw, with 5 cm to spare: the
/// controller's search turns in place); throws cli::CliError after 1000 draws.
RealizedScenario SetUpWorld(const Scenario& scenario, uint64_t seed, World* world);

/// Uniform double in [0, 1) from 53 bits of one draw: portable (see the top).
double Uniform01(uint64_t bits);

}  // namespace vsgrasp::sim
