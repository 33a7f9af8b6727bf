#include "marks.h"

#include <btBulletCollisionCommon.h>

#include <algorithm>
#include <cmath>

#include "bullet_convert.h"
#include "sail/common/check.h"

namespace sail::server {

Marks::Marks(const worlds::MarkSpec& spec, const Eigen::Vector2d& middle_m, double yaw_rad,
             double top_z_m, const btCollisionObject* board, const btCollisionObject* eraser,
             const Eigen::Vector3d& eraser_half_m, const Eigen::Isometry3d& eraser_to_com)
    : min_force_n_(spec.min_force_n),
      felt_m_(spec.felt_m),
      eraser_half_m_(eraser_half_m),
      com_to_eraser_(eraser_to_com.inverse()),
      board_(board),
      eraser_(eraser) {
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

int Marks::Wipe(btDispatcher* dispatcher, double dt_s) {
  // The eraser's summed normal force on the board in this step.
  double impulse_n_s = 0.0;
  for (int m = 0; m < dispatcher->getNumManifolds(); ++m) {
    const btPersistentManifold* manifold = dispatcher->getManifoldByIndexInternal(m);
    if (!(manifold->getBody0() == eraser_ && manifold->getBody1() == board_) &&
        !(manifold->getBody0() == board_ && manifold->getBody1() == eraser_))
      continue;
    for (int c = 0; c < manifold->getNumContacts(); ++c) {
      const btManifoldPoint& p = manifold->getContactPoint(c);
      if (p.getDistance() <= 1e-3) impulse_n_s += p.getAppliedImpulse();  // touching
    }
  }
  last_force_n_ = impulse_n_s / dt_s;
  MarkState& s = state_;
  // No touching contact, too light a press, or a force that is no number
  // (a step that blew up) wipes nothing.
  if (impulse_n_s <= 0 || !(last_force_n_ >= min_force_n_) || s.remaining == 0) return 0;

  // The eraser's lowest face: along the box axis nearest the vertical, on
  // the side facing down.
  const Eigen::Isometry3d eraser = ToEigen(eraser_->getWorldTransform()) * com_to_eraser_;
  const Eigen::Isometry3d to_eraser = eraser.inverse();
  Eigen::Index axis = 0;
  eraser.linear().row(2).cwiseAbs().maxCoeff(&axis);
  const double down = eraser.linear()(2, axis) > 0 ? -1.0 : 1.0;  // face at down * half
  const Eigen::Index u = (axis + 1) % 3, v = (axis + 2) % 3;
  // Cells whose centre lies under that face, within felt_m of it, among
  // those along the strip within the box's reach of its centre.
  const double centre_u = (eraser.translation() - s.start_m).dot(s.along());
  const double reach_m = eraser_half_m_.norm();
  const int i_lo = static_cast<int>(
      std::clamp(std::floor((centre_u - reach_m) / s.cell_along_m), 0.0, double(s.cells_along)));
  const int i_hi = static_cast<int>(
      std::clamp(std::ceil((centre_u + reach_m) / s.cell_along_m), 0.0, double(s.cells_along)));
  int wiped = 0;
  for (int i = i_lo; i < i_hi; ++i)
    for (int j = 0; j < s.cells_across; ++j) {
      uint8_t& cell = s.marked[s.Cell(i, j)];
      if (!cell) continue;
      const Eigen::Vector3d p = to_eraser * s.CellCentre(i, j);
      const double gap_m = down * p[axis] - eraser_half_m_[axis];
      if (std::abs(p[u]) <= eraser_half_m_[u] && std::abs(p[v]) <= eraser_half_m_[v] &&
          gap_m <= felt_m_) {
        cell = 0;
        ++wiped;
      }
    }
  s.remaining -= wiped;
  return wiped;
}

}  // namespace sail::server
