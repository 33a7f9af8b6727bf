// Bullet's deformable-solver headers (btReducedVector, inlined here) trip
// GCC's -Wmaybe-uninitialized in their own code; this file holds nothing
// else, so the warning is silenced for it alone. Clang has no such warning
// group (and -Werror turns an unknown one into an error), so only GCC sees it.
#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#endif

#include "cloth.h"

#include <BulletSoftBody/btDeformableMultiBodyDynamicsWorld.h>
#include <BulletSoftBody/btSoftBodyHelpers.h>

#include "bullet_convert.h"
#include "sail/common/check.h"

namespace sail::server {

namespace {

// The patch of `c` at `pose`, configured but not yet in a world.
std::unique_ptr<btSoftBody> MakePatch(const worlds::ClothSpec& c, const Eigen::Isometry3d& pose,
                                      DeformableForces* forces) {
  SAIL_THROW_UNLESS(forces != nullptr, "cloth '" << c.name << "' needs a deformable physics world");
  btDeformableMultiBodyDynamicsWorld* dw = forces->world();
  const double hx = c.size_m.x() / 2, hy = c.size_m.y() / 2;
  auto corner = [&pose](double x, double y) {
    return ToBt(Eigen::Vector3d(pose * Eigen::Vector3d(x, y, 0)));
  };
  std::unique_ptr<btSoftBody> b(
      btSoftBodyHelpers::CreatePatch(dw->getWorldInfo(), corner(-hx, -hy), corner(hx, -hy),
                                     corner(-hx, hy), corner(hx, hy), c.nodes[0], c.nodes[1],
                                     /*fixeds=*/0, /*gendiags=*/true));
  b->getCollisionShape()->setMargin(0.002);  // a thin cloth
  b->generateBendingConstraints(2);
  b->setTotalMass(c.mass_kg);
  b->m_cfg.kKHR = 1;  // contact hardness with kinematic and rigid bodies
  b->m_cfg.kCHR = 1;
  b->m_cfg.kDF = c.friction;
  // Node contacts with rigid bodies (SDF_RD with SDF_RDN: the table, on
  // which a flat cloth rests by its nodes) and face contacts with multibody
  // links (SDF_MDF: the fingers, which can pinch between nodes). Face
  // contacts with rigid bodies (SDF_RDF) would test every face against the
  // table's box every step, several times the cost of a Folding Cloth tick
  // (docs/performance.md, BM_LockstepInProcess/folding_cloth).
  // And face-face contacts with itself (VF_DD with self-collision: a
  // folded layer lies on the layer beneath instead of passing through it),
  // kept 2 margins (4 mm) apart.
  b->m_cfg.collisions = btSoftBody::fCollision::SDF_RD | btSoftBody::fCollision::SDF_RDN |
                        btSoftBody::fCollision::SDF_MDF | btSoftBody::fCollision::VF_DD;
  b->setSelfCollision(true);
  b->initializeFaceTree();
  b->setCollisionFlags(0);
  b->setActivationState(DISABLE_DEACTIVATION);
  return b;
}

}  // namespace

Cloth::Cloth(const worlds::ClothSpec& c, const Eigen::Isometry3d& pose, DeformableForces* forces)
    : DeformableBody(MakePatch(c, pose, forces), forces,
                     {c.elastic_stiffness, c.damping_stiffness, c.bending_stiffness},
                     "cloth '" + c.name + "'") {}

}  // namespace sail::server
