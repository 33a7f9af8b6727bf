// A cloth (worlds::ClothSpec) in a deformable physics world: a patch of
// nodes under the world's mass-spring and gravity forces, removed from the
// world before it is deleted. Kept apart from sim_world.cc so that Bullet's
// deformable-solver headers are compiled in one translation unit.
#pragma once

#include <memory>
#include <vector>

#include <Eigen/Geometry>

#include "deformable_forces.h"
#include "sail/worlds/world_spec.h"

class btSoftBody;
class btMultiBodyLinkCollider;

namespace sail::server {

class Cloth {
 public:
  // Lays the patch flat at `pose` (the spec's pose with this episode's
  // offsets) in the world of `forces`, which must outlive the cloth.
  Cloth(const worlds::ClothSpec& spec, const Eigen::Isometry3d& pose, DeformableForces* forces);
  ~Cloth();
  Cloth(Cloth&&) noexcept;
  Cloth& operator=(Cloth&&) = delete;
  Cloth(const Cloth&) = delete;

  // Pins `node` to `link` where they are now (Bullet's deformable anchor),
  // until released.
  void Anchor(int node, btMultiBodyLinkCollider* link);
  void Release(const std::vector<int>& nodes);

  int num_nodes() const;
  Eigen::Vector3d NodePosition(int node) const;  // world, m
  Eigen::Vector3d NodeVelocity(int node) const;  // world, m/s
  const btSoftBody& body() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace sail::server
