#include "simulator/contact_filter.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <utility>

namespace vsgrasp::sim {
namespace {

// Half extents of the geom's bounding box in its own frame (MuJoCo's geom_size
// conventions); false for geoms without one here.
inline bool HalfExtents(const mjModel* m, int g, double h[3]) {
  const mjtNum* s = m->geom_size + 3 * g;
  switch (m->geom_type[g]) {
    case mjGEOM_SPHERE:
      h[0] = h[1] = h[2] = s[0];
      return true;
    case mjGEOM_CAPSULE:
      h[0] = h[1] = s[0];
      h[2] = s[1] + s[0];
      return true;
    case mjGEOM_CYLINDER:
      h[0] = h[1] = s[0];
      h[2] = s[1];
      return true;
    case mjGEOM_ELLIPSOID:
    case mjGEOM_BOX:
      h[0] = s[0];
      h[1] = s[1];
      h[2] = s[2];
      return true;
    default:
      return false;  // plane, height field, mesh
  }
}

// The pair's contact margin as mj_collideGeoms sets it (mj_assignMargin).
double PairMargin(const mjModel* m, int g1, int g2) {
  if (m->opt.enableflags & mjENBL_OVERRIDE) return m->opt.o_margin;
  return std::max(m->geom_margin[g1], m->geom_margin[g2]);
}

inline bool BuiltinDiscards(const mjModel* m, int g1, int g2) {
  const int contype1 = m->geom_contype[g1], conaffinity1 = m->geom_conaffinity[g1];
  const int contype2 = m->geom_contype[g2], conaffinity2 = m->geom_conaffinity[g2];
  if (!(contype1 & conaffinity2) && !(contype2 & conaffinity1)) return true;
  const int weld1 = m->body_weldid[m->geom_bodyid[g1]];
  const int weld2 = m->body_weldid[m->geom_bodyid[g2]];
  if (weld1 == weld2) return true;
  const bool filterparent =
      !(m->opt.disableflags & mjDSBL_FILTERPARENT) && weld1 != 0 && weld2 != 0;
  if (filterparent) {
    const int weldparent1 = m->body_weldid[m->body_parentid[weld1]];
    const int weldparent2 = m->body_weldid[m->body_parentid[weld2]];
    if (weld1 == weldparent2 || weld2 == weldparent1) return true;
  }
  return false;
}

inline bool BoxesApart(const mjModel* m, const mjData* d, int g1, int g2, double distance_m) {
  // The larger geom's face axes first: a pair apart from a wall or the ceiling is
  // apart along its normal, so most pairs end after one axis.
  if (m->geom_rbound[g2] > m->geom_rbound[g1]) std::swap(g1, g2);
  double h1[3], h2[3];
  if (!HalfExtents(m, g1, h1) || !HalfExtents(m, g2, h2)) return false;
  // geom_xmat is row-major: the geom's axis j in world coordinates is column j.
  const mjtNum* R1 = d->geom_xmat + 9 * g1;
  const mjtNum* R2 = d->geom_xmat + 9 * g2;
  const mjtNum* p1 = d->geom_xpos + 3 * g1;
  const mjtNum* p2 = d->geom_xpos + 3 * g2;
  const double t[3] = {p2[0] - p1[0], p2[1] - p1[1], p2[2] - p1[2]};
  // C[i][j] = |axis i of geom 1 . axis j of geom 2|, row by row as needed.
  double C[3][3];
  // Geom 1's face axes, its thinnest first (a wall's or the ceiling's normal):
  // the centres' distance along the axis against the sum of the boxes' half
  // widths along it.
  int order[3] = {0, 1, 2};
  if (h1[order[1]] < h1[order[0]]) std::swap(order[0], order[1]);
  if (h1[order[2]] < h1[order[0]]) std::swap(order[0], order[2]);
  for (const int i : order) {
    for (int j = 0; j < 3; ++j) {
      C[i][j] = std::abs(R1[i] * R2[j] + R1[3 + i] * R2[3 + j] + R1[6 + i] * R2[6 + j]);
    }
    const double along = std::abs(R1[i] * t[0] + R1[3 + i] * t[1] + R1[6 + i] * t[2]);
    const double reach = h1[i] + h2[0] * C[i][0] + h2[1] * C[i][1] + h2[2] * C[i][2];
    if (along > reach + distance_m) return true;
  }
  for (int j = 0; j < 3; ++j) {
    const double along = std::abs(R2[j] * t[0] + R2[3 + j] * t[1] + R2[6 + j] * t[2]);
    const double reach = h2[j] + h1[0] * C[0][j] + h1[1] * C[1][j] + h1[2] * C[2][j];
    if (along > reach + distance_m) return true;
  }
  return false;
}

}  // namespace

bool BuiltinFilterDiscards(const mjModel* m, int g1, int g2) { return BuiltinDiscards(m, g1, g2); }

bool GeomBoxesApart(const mjModel* m, const mjData* d, int g1, int g2, double distance_m) {
  return BoxesApart(m, d, g1, g2, distance_m);
}

int ContactFilter(const mjModel* m, mjData* d, int g1, int g2) {
  if (BuiltinDiscards(m, g1, g2)) return 1;
  const double distance_m = PairMargin(m, g1, g2) + kApartSlackM;
  // The bounding spheres first, as MuJoCo tests them next anyway (cheap, and most
  // pairs end here); then the boxes.
  const mjtNum r1 = m->geom_rbound[g1], r2 = m->geom_rbound[g2];
  if (r1 > 0 && r2 > 0) {
    const mjtNum* p1 = d->geom_xpos + 3 * g1;
    const mjtNum* p2 = d->geom_xpos + 3 * g2;
    const double dx = p2[0] - p1[0], dy = p2[1] - p1[1], dz = p2[2] - p1[2];
    const double reach = r1 + r2 + distance_m;
    if (dx * dx + dy * dy + dz * dz > reach * reach) return 1;
  }
  return BoxesApart(m, d, g1, g2, distance_m) ? 1 : 0;
}

void InstallContactFilter() {
  if (mjcb_contactfilter == ContactFilter) return;
  if (mjcb_contactfilter != nullptr) {
    throw std::logic_error("another MuJoCo contact filter (mjcb_contactfilter) is installed");
  }
  mjcb_contactfilter = ContactFilter;
}

}  // namespace vsgrasp::sim
