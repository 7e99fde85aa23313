#pragma once

// A contact filter for MuJoCo 2.2 that skips the narrow phase of geom pairs that
// cannot touch, and changes no contact.
//
// Why: MuJoCo 2.2's broad phase pairs the world body with every body, and its only
// test before the narrow phase is a bounding sphere. The home scene's walls and
// ceiling are boxes 5-6 m long (bounding spheres of 3.2-3.5 m radius), so without
// this filter every geom of the robot and of the objects is narrow-phased against
// each of them every step: 184 pair tests a step, of which about 10 make contacts
// (sim_step_benchmark --pairs), a third to half of the time of a physics step.
//
// What: GeomBoxesApart() is a separating-axis test on the two geoms' oriented
// bounding boxes (exact boxes for box, sphere, cylinder, capsule and ellipsoid
// geoms; the six face axes only, so it may keep a pair that is apart but never
// drops one that overlaps). A pair whose boxes are apart by more than the contact
// margin plus kApartSlackM cannot make a contact: every narrow-phase function
// returns contacts only within the margin, and the slack covers their tolerances
// (libccd's MPR stops at mpr_tolerance, 1e-6 m by default). Dropping pairs that
// make no contact leaves d->contact as it was, in the same order: the same physics
// bit for bit (tests/simulator/contact_filter_test.cc checks both claims).
//
// MuJoCo's user filter replaces its built-in one (contype/conaffinity, same weld
// body, the parent filter), so BuiltinFilterDiscards() re-implements that first.
// mjcb_contactfilter is a process-wide callback: InstallContactFilter() sets it
// for every model in the process (World's constructor calls it); the filter is
// exact for any model, so that is safe.

#include <mujoco/mujoco.h>

namespace vsgrasp::sim {

/// Extra distance (m) beyond the margin before a pair counts as apart.
inline constexpr double kApartSlackM = 1e-3;

/// MuJoCo 2.2's built-in filter (engine_collision_driver.c, mj_contactFilter):
/// true if contype/conaffinity forbid the pair, both geoms are on one weld body,
/// or (parent filter enabled, neither welded to the world) one weld body is the
/// other's parent.
bool BuiltinFilterDiscards(const mjModel* m, int g1, int g2);

/// True if the oriented bounding boxes of geoms g1 and g2 (their poses in `d`) are
/// apart by more than `distance_m` along one of their face axes. False for a geom
/// without a box here (plane, height field, mesh).
bool GeomBoxesApart(const mjModel* m, const mjData* d, int g1, int g2, double distance_m);

/// The callback (mjfConFilt): 1 to discard the pair, 0 to narrow-phase it.
int ContactFilter(const mjModel* m, mjData* d, int g1, int g2);

/// Sets mjcb_contactfilter to ContactFilter. Throws std::logic_error if another
/// filter is installed (replacing it would silently change that code's physics).
void InstallContactFilter();

}  // namespace vsgrasp::sim
