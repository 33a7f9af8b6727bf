// The Bullet multibody world every simulated scene lives in: fixed step,
// fixed solver settings, deterministic pair ordering, no sleeping. A scene
// with deformable bodies (cloth) gets Bullet's deformable multibody world,
// which steps them implicitly with the rigid bodies and the robots; other
// scenes keep the plain multibody world.
#pragma once

#include <memory>

#include <Eigen/Core>

#include "sail/worlds/world_spec.h"

class btMultiBodyDynamicsWorld;
class btDeformableMultiBodyDynamicsWorld;

namespace sail::server {

struct PhysicsConfig {
  double dt_s = 0.001;         // fixed physics step
  int solver_iterations = 50;  // at most; stops early once converged
  // World frame; a SimWorld passes its world file's (worlds::PhysicsSpec).
  Eigen::Vector3d gravity_m_s2{0.0, 0.0, -kStandardGravity_m_s2};
  bool deformable = false;  // build the deformable world (the scene has cloth)
};

class PhysicsWorld {
 public:
  // Throws sail::Error on a non-positive step or iteration count.
  explicit PhysicsWorld(const PhysicsConfig& config = {});
  ~PhysicsWorld();
  PhysicsWorld(const PhysicsWorld&) = delete;
  PhysicsWorld& operator=(const PhysicsWorld&) = delete;

  // Advances exactly one fixed step of config().dt_s.
  void Step();
  // Simulated time since construction: steps() * dt_s.
  double time_s() const;
  long long steps() const;

  const PhysicsConfig& config() const;
  btMultiBodyDynamicsWorld* world();
  // The same world as a deformable one; nullptr unless config().deformable.
  btDeformableMultiBodyDynamicsWorld* deformable_world();

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace sail::server
