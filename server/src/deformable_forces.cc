// Bullet's deformable-solver headers (btReducedVector, inlined here) trip
// GCC's -Wmaybe-uninitialized in their own code; this file holds nothing
// else, so the warning is silenced for it alone. Clang has no such warning
// group (and -Werror turns an unknown one into an error), so only GCC sees it.
#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#endif

#include "deformable_forces.h"

#include <BulletSoftBody/btDeformableGravityForce.h>
#include <BulletSoftBody/btDeformableMassSpringForce.h>
#include <BulletSoftBody/btDeformableMultiBodyDynamicsWorld.h>

#include <optional>

#include "bullet_convert.h"
#include "sail/common/check.h"

namespace sail::server {

struct DeformableForces::Impl {
  Eigen::Vector3d gravity_m_s2;
  std::optional<SpringStiffness> stiffness;  // of the first body
  std::unique_ptr<btDeformableMassSpringForce> springs;
  std::unique_ptr<btDeformableGravityForce> gravity;
};

DeformableForces::DeformableForces(btDeformableMultiBodyDynamicsWorld* world,
                                   const Eigen::Vector3d& gravity_m_s2)
    : impl_(std::make_unique<Impl>()), world_(world) {
  SAIL_THROW_UNLESS(world != nullptr, "deformable forces need a deformable physics world");
  impl_->gravity_m_s2 = gravity_m_s2;
}

// Destroyed before the physics world (the scene declares it after), whose
// force list then still points at the forces: every body is removed first
// (Remove), and Bullet 3.24's world and solver destructors do not touch the
// forces.
DeformableForces::~DeformableForces() = default;

void DeformableForces::Add(btSoftBody* body, const SpringStiffness& s, const std::string& what) {
  if (!impl_->stiffness) {
    impl_->stiffness = s;
    impl_->springs = std::make_unique<btDeformableMassSpringForce>(
        s.elastic, s.damping, /*conserve_angular=*/true, s.bending < 0 ? s.elastic : s.bending);
    impl_->gravity = std::make_unique<btDeformableGravityForce>(ToBt(impl_->gravity_m_s2));
  }
  const SpringStiffness& w = *impl_->stiffness;
  SAIL_THROW_UNLESS(s.elastic == w.elastic && s.damping == w.damping &&
                        (s.bending < 0 || w.bending < 0 || s.bending == w.bending),
                    what << ": stiffness (elastic " << s.elastic << ", damping " << s.damping
                         << ", bending " << s.bending << ") differs from the world's other soft "
                         << "bodies' (" << w.elastic << ", " << w.damping << ", " << w.bending
                         << "); Bullet's deformable world applies one mass-spring force to all "
                         << "of them");
  // The force's bending stiffness is fixed when it is made; bodies without
  // bending springs (soft objects) do not mind it, cloths must come first.
  SAIL_THROW_UNLESS(!(w.bending < 0 && s.bending >= 0),
                    what << ": a cloth added after a soft object (add cloths first)");
  world_->addSoftBody(body);
  world_->addForce(body, impl_->springs.get());
  world_->addForce(body, impl_->gravity.get());
}

void DeformableForces::Remove(btSoftBody* body) {
  if (impl_->springs) impl_->springs->removeSoftBody(body);
  if (impl_->gravity) impl_->gravity->removeSoftBody(body);
  world_->removeSoftBody(body);
}

}  // namespace sail::server
