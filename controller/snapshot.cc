#include "controller/snapshot.h"

#include <algorithm>

#include "controller/target_tracking.h"

namespace vsgrasp {

bool TakeSnapshot(ControllerContext& ctx, const ControllerInputs& in, std::int64_t not_before_utime,
                  Snapshot* snap) {
  if (in.detections.image_utime <= not_before_utime) return false;
  if (snap->frames > 0 && in.detections.image_utime <= snap->image_utime) return false;
  bool identified_now = false;
  const int i = FindTarget(ctx, in, &identified_now);
  if (i < 0) return false;
  const MarkInput& m = in.detections.marks[i];
  if (snap->frames == 0) {
    snap->count = 0;
    snap->odom_T_base = ctx.OdomTBase();
    snap->arm_rad = ArmJoints(in);
  }
  snap->image_utime = in.detections.image_utime;
  for (int k = 0; k < m.num_points && k < kMaxMarkPoints; ++k) {
    const MarkPointInput& p = m.points[k];
    if (p.id < 0 || !p.normalized.allFinite()) continue;  // unordered corners: no identity
    int j = 0;
    while (j < snap->count && snap->ids[j] != p.id) ++j;
    if (j == snap->count) {
      if (snap->frames > 0 || snap->count >= kMaxMarkPoints) continue;  // not in frame 1
      snap->ids[j] = p.id;
      snap->normalized[j].setZero();
      snap->hits[j] = 0;
      snap->mark_mm[j] = p.mark_mm;
      ++snap->count;
    }
    snap->normalized[j] += p.normalized;
    ++snap->hits[j];
  }
  ctx.mark.last_center = m.center_normalized;
  if (++snap->frames < std::max(1, ctx.config.snapshot_frames)) return false;
  // Average, keeping only the ids seen in every frame.
  int n = 0;
  for (int j = 0; j < snap->count; ++j) {
    if (snap->hits[j] != snap->frames) continue;
    snap->ids[n] = snap->ids[j];
    snap->normalized[n] = snap->normalized[j] / snap->hits[j];
    snap->mark_mm[n] = snap->mark_mm[j];
    ++n;
  }
  snap->count = n;
  return true;
}

}  // namespace vsgrasp
