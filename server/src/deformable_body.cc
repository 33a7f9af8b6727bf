// Bullet's deformable-solver headers (btReducedVector, inlined here) trip
// GCC's -Wmaybe-uninitialized in their own code; this file holds nothing
// else, so the warning is silenced for it alone. Clang has no such warning
// group (and -Werror turns an unknown one into an error), so only GCC sees it.
#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#endif

#include "deformable_body.h"

#include <BulletSoftBody/btDeformableMultiBodyDynamicsWorld.h>

#include "bullet_convert.h"
#include "sail/common/check.h"

namespace sail::server {

DeformableBody::DeformableBody(std::unique_ptr<btSoftBody> body, DeformableForces* forces,
                               const SpringStiffness& stiffness, std::string what)
    : body_(std::move(body)), forces_(forces), what_(std::move(what)) {
  SAIL_THROW_UNLESS(body_ != nullptr && forces_ != nullptr,
                    what_ << " needs a deformable physics world");
  forces_->Add(body_.get(), stiffness, what_);
}

DeformableBody::~DeformableBody() {
  if (body_) forces_->Remove(body_.get());
}

DeformableBody::DeformableBody(DeformableBody&&) noexcept = default;

void DeformableBody::Anchor(int node, btMultiBodyLinkCollider* link) {
  SAIL_THROW_UNLESS(node >= 0 && node < num_nodes() && link != nullptr,
                    what_ << ": cannot anchor node " << node << " of " << num_nodes()
                          << (link == nullptr ? " (no link)" : ""));
  body_->appendDeformableAnchor(node, link);
}

void DeformableBody::Release(const std::vector<int>& nodes) {
  for (int node : nodes) body_->removeAnchor(node);
}

int DeformableBody::num_nodes() const { return body_->m_nodes.size(); }

Eigen::Vector3d DeformableBody::NodePosition(int node) const {
  return ToEigen(body_->m_nodes.at(node).m_x);
}

Eigen::Vector3d DeformableBody::NodeVelocity(int node) const {
  return ToEigen(body_->m_nodes.at(node).m_v);
}

bool DeformableBody::Touches(const std::function<bool(const btCollisionObject*)>& is_it) const {
  for (int i = 0; i < body_->m_nodeRigidContacts.size(); ++i)
    if (is_it(body_->m_nodeRigidContacts[i].m_cti.m_colObj)) return true;
  for (int i = 0; i < body_->m_faceRigidContacts.size(); ++i)
    if (is_it(body_->m_faceRigidContacts[i].m_cti.m_colObj)) return true;
  return false;
}

}  // namespace sail::server
