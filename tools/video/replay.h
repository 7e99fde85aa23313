#pragma once

// Kinematic replay of a recorded episode (an LCM log written by vsgrasp-launch's
// lcm-logger) in the simulator's MuJoCo world, for vsgrasp-video.
//
// What a log gives and what replay takes from it:
//  - SIM_GROUND_TRUTH (50 Hz): the base's true pose, the gripper's true opening and
//    every free object's pose (object frame: centre of its bottom face);
//  - ARM_STATUS (100 Hz): the four module positions (the ground truth carries only
//    theta4..6, not the first module's joint);
//  - SERVO_STATUS (optional): the controller's phase, for the caption.
// The state at a time t is the newest ground truth at or before t and the arm status
// of that same tick (zero-order hold, no interpolation: what is shown was logged). CAMERA_IMAGE is
// not in an episode's log (vsgrasp-episode excludes it), so the eye-in-hand view is re-rendered
// from that state; lighting changes of a scenario are not in the log and are not
// reproduced.
//
// Every problem with the log (unreadable, no ground truth, a message that does not
// decode as its channel's type, an object the scene does not have) throws
// ReplayError with one line that says which.

#include <cstdint>
#include <map>
#include <stdexcept>
#include <string>
#include <vector>

#include "common/math/rotation.h"
#include "simulator/world.h"
#include "vsgrasp_lcm/arm_status_t.hpp"
#include "vsgrasp_lcm/ground_truth_t.hpp"
#include "vsgrasp_lcm/servo_status_t.hpp"

namespace vsgrasp::video {

class ReplayError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// The channels replay reads, decoded, each sorted by its message's utime.
struct EpisodeLog {
  std::vector<vsgrasp_lcm::ground_truth_t> ground_truth;
  std::vector<vsgrasp_lcm::arm_status_t> arm;
  std::vector<vsgrasp_lcm::servo_status_t> servo;
  int64_t start_utime = 0;  // first ground truth
  int64_t end_utime = 0;    // last ground truth
  double duration_s() const { return 1e-6 * static_cast<double>(end_utime - start_utime); }
};

/// Reads `path`. Other channels are skipped. Throws ReplayError if the file is not
/// an LCM log, has no SIM_GROUND_TRUTH or no ARM_STATUS message, a message on one
/// of the three channels does not decode as its type (another layout), or a ground
/// truth or arm status holds a non-finite value or a non-unit quaternion.
EpisodeLog ReadEpisodeLog(const std::string& path);

/// The newest ground truth at or before `utime`, the newest arm status at or before
/// that ground truth's utime (the state of one tick), the newest servo status at or
/// before `utime`. Before a channel's first message, its first; servo is null when
/// the log has none.
struct ReplayState {
  int64_t utime = 0;
  const vsgrasp_lcm::ground_truth_t* ground_truth = nullptr;
  const vsgrasp_lcm::arm_status_t* arm = nullptr;
  const vsgrasp_lcm::servo_status_t* servo = nullptr;
};
ReplayState StateAt(const EpisodeLog& log, int64_t utime);

/// Sets a World to logged states (base, arm, gripper, objects) and runs mj_forward.
class SceneReplayer {
 public:
  /// Learns from `world` the base body's offset from its planar joints, each free
  /// body's offset from its object frame, and the object ids of the ground truth
  /// (payload name + serial for marked bodies, as vsgrasp-sim names them, else the
  /// body's name). `world` must outlive this.
  explicit SceneReplayer(sim::World* world);

  /// Applies `state`. Throws ReplayError if an object of the ground truth is not in
  /// the scene or the arm status lacks a module.
  void Apply(const ReplayState& state);

  /// After Apply: how far the replayed camera frame is from the logged one (the
  /// ground truth's world_T_camera), m and rad. Large when the scene is not the one
  /// recorded. vsgrasp-sim logs the poses and the joints of one instant
  /// (World::UpdatePoses), so with its logs it is zero to rounding; a log whose
  /// poses lag its joints by one physics step shows that step's camera motion.
  double camera_mismatch_m() const { return camera_mismatch_m_; }
  double camera_mismatch_rad() const { return camera_mismatch_rad_; }

  /// The object ids the scene knows, to the body each names.
  const std::map<std::string, std::string>& bodies_by_id() const { return bodies_by_id_; }

 private:
  sim::World* world_;
  Transform base_body_in_joint_frame_cm_;  // base body at planar pose 0
  std::map<std::string, std::string> bodies_by_id_;
  std::map<std::string, Transform> body_in_object_frame_cm_;  // by body
  double camera_mismatch_m_ = 0, camera_mismatch_rad_ = 0;
};

}  // namespace vsgrasp::video
