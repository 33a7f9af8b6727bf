#include "marks.h"

#include <btBulletCollisionCommon.h>

#include <algorithm>
#include <cmath>

#include "bullet_convert.h"
#include "sail/common/check.h"

namespace sail::server {
namespace {

// Twice the signed area of the triangle (o, a, b): > 0 when b lies left of
// o -> a.
double Cross(const Eigen::Vector2d& o, const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
  return (a.x() - o.x()) * (b.y() - o.y()) - (a.y() - o.y()) * (b.x() - o.x());
}

// The convex hull of `points`, counter-clockwise (Andrew's monotone chain);
// one or two points for a point or a segment.
std::vector<Eigen::Vector2d> ConvexHull(std::vector<Eigen::Vector2d> points) {
  std::sort(points.begin(), points.end(), [](const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
    return a.x() < b.x() || (a.x() == b.x() && a.y() < b.y());
  });
  points.erase(std::unique(points.begin(), points.end(),
                           [](const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
                             return (a - b).squaredNorm() < 1e-18;
                           }),
               points.end());
  if (points.size() < 3) return points;
  std::vector<Eigen::Vector2d> hull(2 * points.size());
  size_t k = 0;
  for (size_t i = 0; i < points.size(); ++i) {
    while (k >= 2 && Cross(hull[k - 2], hull[k - 1], points[i]) <= 0) --k;
    hull[k++] = points[i];
  }
  for (size_t i = points.size() - 1, lower = k + 1; i-- > 0;) {
    while (k >= lower && Cross(hull[k - 2], hull[k - 1], points[i]) <= 0) --k;
    hull[k++] = points[i];
  }
  hull.resize(k - 1);
  return hull;
}

double SegmentDistance(const Eigen::Vector2d& p, const Eigen::Vector2d& a,
                       const Eigen::Vector2d& b) {
  const Eigen::Vector2d ab = b - a;
  const double t =
      ab.squaredNorm() > 0 ? std::clamp((p - a).dot(ab) / ab.squaredNorm(), 0.0, 1.0) : 0.0;
  return (p - (a + t * ab)).norm();
}

// Distance from `p` to the hull (0 inside it).
double HullDistance(const Eigen::Vector2d& p, const std::vector<Eigen::Vector2d>& hull) {
  if (hull.size() == 1) return (p - hull[0]).norm();
  if (hull.size() == 2) return SegmentDistance(p, hull[0], hull[1]);
  bool inside = true;
  double d = INFINITY;
  for (size_t i = 0; i < hull.size(); ++i) {
    const Eigen::Vector2d &a = hull[i], &b = hull[(i + 1) % hull.size()];
    inside = inside && Cross(a, b, p) >= 0;
    d = std::min(d, SegmentDistance(p, a, b));
  }
  return inside ? 0.0 : d;
}

}  // namespace

Marks::Marks(const worlds::MarkSpec& spec, const Eigen::Vector2d& middle_m, double yaw_rad,
             double top_z_m, const btCollisionObject* board, const btCollisionObject* eraser)
    : min_force_n_(spec.min_force_n), board_(board), eraser_(eraser) {
  SAIL_THROW_UNLESS(board && eraser, "marks '" << spec.name << "' need a board and an eraser");
  const Eigen::Vector2d half =
      Eigen::Rotation2Dd(yaw_rad) * Eigen::Vector2d((spec.end_m - spec.start_m) / 2);
  const double length_m = 2 * half.norm();
  MarkState& s = state_;
  s.name = spec.name;
  s.start_m << middle_m - half, top_z_m;
  s.end_m << middle_m + half, top_z_m;
  s.width_m = spec.width_m;
  s.cells_along = std::max(1, static_cast<int>(std::ceil(length_m / spec.cell_m - 1e-9)));
  s.cells_across = std::max(1, static_cast<int>(std::ceil(spec.width_m / spec.cell_m - 1e-9)));
  s.cell_along_m = length_m / s.cells_along;
  s.cell_across_m = spec.width_m / s.cells_across;
  s.marked.assign(static_cast<size_t>(s.cells_along) * static_cast<size_t>(s.cells_across), 1);
  s.remaining = static_cast<int>(s.marked.size());
  s.color_rgba = spec.color_rgba;
}

int Marks::Wipe(const btDispatcher& dispatcher, double dt_s) {
  // The eraser's touching contacts with the board: their summed normal
  // force and their points in the strip's frame (u along it from its start,
  // v across from its centre line).
  MarkState& s = state_;
  const Eigen::Vector3d along = s.along(), across = s.across();
  double impulse_n_s = 0.0;
  std::vector<Eigen::Vector2d> points;
  for (int m = 0; m < dispatcher.getNumManifolds(); ++m) {
    const btPersistentManifold* manifold =
        const_cast<btDispatcher&>(dispatcher).getManifoldByIndexInternal(m);
    const bool eraser_first = manifold->getBody0() == eraser_ && manifold->getBody1() == board_;
    if (!eraser_first && !(manifold->getBody0() == board_ && manifold->getBody1() == eraser_))
      continue;
    for (int c = 0; c < manifold->getNumContacts(); ++c) {
      const btManifoldPoint& p = manifold->getContactPoint(c);
      if (p.getDistance() > 1e-3) continue;  // within the breaking threshold, not touching
      impulse_n_s += p.getAppliedImpulse();
      const Eigen::Vector3d at =
          ToEigen(eraser_first ? p.getPositionWorldOnB() : p.getPositionWorldOnA()) - s.start_m;
      points.emplace_back(at.dot(along), at.dot(across));
    }
  }
  last_force_n_ = impulse_n_s / dt_s;
  if (points.empty() || last_force_n_ < min_force_n_ || s.remaining == 0) return 0;

  // Cells whose centre lies within half a cell of the footprint.
  const std::vector<Eigen::Vector2d> hull = ConvexHull(points);
  const double pad_m = 0.5 * std::max(s.cell_along_m, s.cell_across_m);
  double u_lo = INFINITY, u_hi = -INFINITY;
  for (const auto& p : hull) {
    u_lo = std::min(u_lo, p.x());
    u_hi = std::max(u_hi, p.x());
  }
  const int i_lo = std::max(0, static_cast<int>(std::floor((u_lo - pad_m) / s.cell_along_m)));
  const int i_hi =
      std::min(s.cells_along - 1, static_cast<int>(std::floor((u_hi + pad_m) / s.cell_along_m)));
  int wiped = 0;
  for (int i = i_lo; i <= i_hi; ++i)
    for (int j = 0; j < s.cells_across; ++j) {
      uint8_t& cell = s.marked[s.Cell(i, j)];
      if (!cell) continue;
      const Eigen::Vector2d centre((i + 0.5) * s.cell_along_m,
                                   -s.width_m / 2 + (j + 0.5) * s.cell_across_m);
      if (HullDistance(centre, hull) <= pad_m + 1e-12) {
        cell = 0;
        ++wiped;
      }
    }
  s.remaining -= wiped;
  return wiped;
}

}  // namespace sail::server
