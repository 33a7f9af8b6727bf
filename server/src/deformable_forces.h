// The forces of a deformable world's soft bodies (cloths and soft
// objects): one mass-spring force and one gravity force for all of them.
// Bullet's deformable world keeps one force of each type (addForce adds a
// body to the force of that type it already has and ignores the new one),
// so per-body force objects would silently share the first body's
// stiffness and dangle once that body is gone. The forces are the world's
// here, made with the first body's stiffness; a body with another is
// refused (the world loader refuses such worlds first).
#pragma once

#include <memory>
#include <string>

#include <Eigen/Core>

class btSoftBody;
class btDeformableMultiBodyDynamicsWorld;

namespace sail::server {

struct SpringStiffness {
  double elastic = 0.0;   // N/m, every spring
  double damping = 0.0;   // N s/m
  double bending = -1.0;  // N/m, bending springs (a cloth's); < 0: none
};

class DeformableForces {
 public:
  // `world` must outlive this; gravity in m/s^2.
  DeformableForces(btDeformableMultiBodyDynamicsWorld* world, const Eigen::Vector3d& gravity_m_s2);
  ~DeformableForces();
  DeformableForces(const DeformableForces&) = delete;
  DeformableForces& operator=(const DeformableForces&) = delete;

  // Adds `body` to the world with the world's spring and gravity forces;
  // throws sail::Error naming `what` when its stiffness differs from the
  // world's first body's, or when it is a cloth (bending >= 0) after a soft
  // object (whose force was made without bending springs).
  void Add(btSoftBody* body, const SpringStiffness& stiffness, const std::string& what);
  // Takes `body` out of the forces and the world.
  void Remove(btSoftBody* body);
  btDeformableMultiBodyDynamicsWorld* world() const { return world_; }

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
  btDeformableMultiBodyDynamicsWorld* world_;
};

}  // namespace sail::server
