// A strip of marks on a board (worlds::MarkSpec) and the rule that wipes
// them: after each physics step, the eraser's contacts with the board whose
// normal forces sum to at least min_force_n wipe every cell whose centre
// lies within half a cell of the contacts' footprint (their convex hull on
// the board's top face). A box pressed flat touches the board at its
// face's corners, so its whole face wipes; tilted onto an edge, that edge.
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
  Marks(const worlds::MarkSpec& spec, const Eigen::Vector2d& middle_m, double yaw_rad,
        double top_z_m, const btCollisionObject* board, const btCollisionObject* eraser);

  // Wipes what the last step's contacts press on; returns how many cells
  // it wiped.
  int Wipe(const btDispatcher& dispatcher, double dt_s);
  // Total normal force of the eraser on the board in the last step, N.
  double last_force_n() const { return last_force_n_; }

  const MarkState& state() const { return state_; }

 private:
  MarkState state_;
  double min_force_n_;
  const btCollisionObject* board_;
  const btCollisionObject* eraser_;
  double last_force_n_ = 0.0;
};

}  // namespace sail::server
