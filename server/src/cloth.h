// A cloth (worlds::ClothSpec) in a deformable physics world: a patch of
// nodes joined by stretch, shear and bending springs, laid flat. Its
// anchoring, nodes and contacts are DeformableBody's.
#pragma once

#include <Eigen/Geometry>

#include "deformable_body.h"
#include "sail/worlds/world_spec.h"

namespace sail::server {

class Cloth : public DeformableBody {
 public:
  // Lays the patch flat at `pose` (the spec's pose with this episode's
  // offsets) in the world of `forces`, which must outlive the cloth.
  Cloth(const worlds::ClothSpec& spec, const Eigen::Isometry3d& pose, DeformableForces* forces);
};

}  // namespace sail::server
