#pragma once

// Which ring of a detection frame the controller servoes on, what it
// remembers of the others, and where SEARCH looks next: the mark selection
// SEARCH, APPROACH and the snapshots of LOOK and MOVE share.
//
// A ring is the task's object once its code decodes as the task's name and
// serial; a decoded mark of another object is remembered by its position
// (SearchMemory::Reject) and ignored from then on; an undecoded ring is a
// candidate (codes decode only from close by). Positions are in the corrected
// odometry frame, cm, from the ring's image (centre, area) at its printed
// diameter, or undecoded_diameter_mm while its code is unread
// (EstimateBaseTMark). Allocation-free.

#include <Eigen/Core>

#include "controller/controller_context.h"

namespace vsgrasp {

/// The mark to servo on in the newest frame: the task's object when decoded
/// (*identified_now; its position is remembered); otherwise (not yet
/// identified) an undecoded ring that is not a rejected one, nearest to the
/// one tracked so far, else the largest (oblique ones only when there is no
/// other). Files other objects' marks as rejected and the other undecoded
/// rings as candidates. -1 if none.
int FindTarget(ControllerContext& ctx, const ControllerInputs& in, bool* identified_now);

/// The camera's viewing ray through the mark's centre, odometry frame (cm; dir a unit vector).
void ViewingRay(const ControllerContext& ctx, const ControllerInputs& in, const MarkInput& mark,
                Eigen::Vector3d* origin_cm, Eigen::Vector3d* dir);
/// How far (cm) the viewing ray through the mark's centre passes from a point
/// of the odometry frame; huge when the point is behind the camera.
double ViewingRayMissCm(const ControllerContext& ctx, const ControllerInputs& in,
                        const MarkInput& mark, const Eigen::Vector3d& odom_p_cm);
/// The ring lies on a ray through a rejected mark (reject_radius_cm).
bool IsRejected(const ControllerContext& ctx, const ControllerInputs& in, const MarkInput& mark);
/// Remembers the mark as another object's (or unreachable) at its estimated position.
void Reject(ControllerContext& ctx, const ControllerInputs& in, const MarkInput& mark);
/// Remembers an undecoded ring as a candidate to look at later.
void RememberCandidate(ControllerContext& ctx, const ControllerInputs& in, const MarkInput& mark);

/// Sets the aim: the target's last decoded position (unless tried), else
/// the best remembered candidate ring (while not identified); none if neither.
void AimNext(ControllerContext& ctx);
/// Whether the ring lies on a ray through the aim (SearchMemory's spread).
bool MatchesAim(const ControllerContext& ctx, const ControllerInputs& in, const MarkInput& mark);
/// Sets SEARCH's turn direction: after a rejection the shorter way toward the
/// aim, else the nearest candidate; after a loss, toward the side of the
/// image where the mark was last seen.
void SetSearchTurn(ControllerContext& ctx, bool after_rejection);

/// The ring lies wholly in view: not flagged as cut, its centre at least
/// look_border_margin outer radii (from its area) inside the image.
bool RingWhollyInView(const ServoConfig& config, const MarkInput& mark);

/// The task's mark decoded: its desired grasp (DesiredGrasp, the first style
/// chosen from this one view) and the approach law's goal. False (the task
/// FAILED) when the payload allows no grasp.
bool IdentifyTarget(ControllerContext& ctx, const ControllerInputs& in, const MarkInput& mark);

}  // namespace vsgrasp
