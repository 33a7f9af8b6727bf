// A strip of marks on a board (worlds::MarkSpec) and the rule that wipes
// them: after each physics step in which the eraser's contacts with the
// board press with normal forces summing to at least min_force_n, every
// cell under the eraser's lowest face wipes where that face lies within
// felt_m of the board (a felt face gives a little: a box tilted by a
// fraction of a degree still wipes under all of it, one tipped onto an edge
// only near that edge).
#pragma once

#include "sail/server/sim_world.h"
#include "sail/worlds/world_spec.h"

class btCollisionObject;
class btDispatcher;

namespace sail::server {

class Marks {
 public:
  // Lays the strip with its middle at `middle_m` (x-y, world), turned by
  // `yaw_rad` from the spec's direction, on the board's top face at
  // `top_z_m`, every cell marked. `board` and `eraser` are the bodies whose
  // contacts wipe it; they must outlive the marks.
  // `eraser_to_com` is the eraser's centre of mass in its box frame, where
  // the box spans +- eraser_half_m.
  Marks(const worlds::MarkSpec& spec, const Eigen::Vector2d& middle_m, double yaw_rad,
        double top_z_m, const btCollisionObject* board, const btCollisionObject* eraser,
        const Eigen::Vector3d& eraser_half_m, const Eigen::Isometry3d& eraser_to_com);

  // Wipes what the last step's contacts press on; returns how many cells
  // it wiped.
  int Wipe(btDispatcher* dispatcher, double dt_s);
  // Total normal force of the eraser on the board in the last step, N.
  double last_force_n() const { return last_force_n_; }

  const MarkState& state() const { return state_; }

 private:
  MarkState state_;
  double min_force_n_, felt_m_;
  Eigen::Vector3d eraser_half_m_;
  Eigen::Isometry3d com_to_eraser_;
  const btCollisionObject* board_;
  const btCollisionObject* eraser_;
  double last_force_n_ = 0.0;
};

}  // namespace sail::server
