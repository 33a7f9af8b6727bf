// A soft body (Bullet's btSoftBody) in a deformable physics world: what a
// cloth and a soft object share. It joins the world's mass-spring and
// gravity forces when made and leaves them, and the world, before it is
// deleted; its nodes can be pinned to a multibody link (a finger) and let
// go. Kept apart from sim_world.cc so that Bullet's deformable-solver
// headers are compiled in few translation units.
#pragma once

#include <functional>
#include <memory>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "deformable_forces.h"

class btSoftBody;
class btCollisionObject;
class btMultiBodyLinkCollider;

namespace sail::server {

class DeformableBody {
 public:
  virtual ~DeformableBody();
  DeformableBody& operator=(DeformableBody&&) = delete;
  DeformableBody(const DeformableBody&) = delete;

  // Pins `node` to `link` where they are now (Bullet's deformable anchor),
  // until released. Throws sail::Error for a node out of range or no link.
  void Anchor(int node, btMultiBodyLinkCollider* link);
  void Release(const std::vector<int>& nodes);

  int num_nodes() const;
  Eigen::Vector3d NodePosition(int node) const;  // world, m
  Eigen::Vector3d NodeVelocity(int node) const;  // world, m/s

  // Whether any of the body's contacts of the last step (its nodes' and
  // faces' with rigid bodies and multibody links) is with an object for
  // which `is_it` is true.
  bool Touches(const std::function<bool(const btCollisionObject*)>& is_it) const;

 protected:
  // Moved only as the cloth or soft object it is part of (no slicing).
  DeformableBody(DeformableBody&&) noexcept;
  // Adds `body` (built and configured) to the world of `forces`, which must
  // outlive this, with `stiffness`; `what` names it in errors ("cloth 'c'").
  DeformableBody(std::unique_ptr<btSoftBody> body, DeformableForces* forces,
                 const SpringStiffness& stiffness, std::string what);

 private:
  std::unique_ptr<btSoftBody> body_;
  DeformableForces* forces_ = nullptr;
  std::string what_;
};

}  // namespace sail::server
