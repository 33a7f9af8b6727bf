// A soft object (worlds::SoftSpec) in a deformable physics world: a
// tetrahedral mesh of nodes whose edges are springs under the world's
// mass-spring and gravity forces, removed from the world before it is
// deleted. Its rest shape and
// tetrahedra are built here; its pose is the best rigid fit of the nodes to
// their rest positions. Kept apart from sim_world.cc, as the cloth is, so
// that Bullet's deformable-solver headers are compiled in few translation
// units.
#pragma once

#include <array>
#include <functional>
#include <memory>
#include <vector>

#include <Eigen/Geometry>

#include "deformable_forces.h"
#include "sail/worlds/world_spec.h"

class btSoftBody;
class btCollisionObject;
class btMultiBodyLinkCollider;

namespace sail::server {

// The rest shape of a soft object in its object frame (origin at the centre
// of its box, bottom face at z = -size_z / 2): one node per grid point, node
// i + nx * (j + ny * k) at grid point (i, j, k); the tetrahedra (six per
// grid cell, all sharing the cell's (0,0,0)-(1,1,1) diagonal, so that
// neighbouring cells' faces match); and the boundary triangles, each wound
// counter-clockwise seen from outside.
struct SoftMesh {
  Eigen::Matrix<double, Eigen::Dynamic, 3, Eigen::RowMajor> rest_m;
  std::vector<std::array<int, 4>> tetrahedra;
  std::vector<std::array<int, 3>> faces;
};

// The mesh of `soft` with its box of full extents `size_m` (length and
// width already scaled for the episode).
SoftMesh BuildSoftMesh(const worlds::SoftSpec& soft, const Eigen::Vector3d& size_m);

class SoftBody {
 public:
  // Builds `mesh` at `pose` (the object's pose this episode) with `mass_kg`
  // spread evenly over its nodes, in the world of `forces`, which must
  // outlive the body.
  SoftBody(const std::string& name, const worlds::SoftSpec& soft, SoftMesh mesh,
           const Eigen::Isometry3d& pose, double mass_kg, double friction,
           DeformableForces* forces);
  ~SoftBody();
  SoftBody(SoftBody&&) noexcept;
  SoftBody& operator=(SoftBody&&) = delete;
  SoftBody(const SoftBody&) = delete;

  // Pins `node` to `link` where they are now (Bullet's deformable anchor),
  // until released.
  void Anchor(int node, btMultiBodyLinkCollider* link);
  void Release(const std::vector<int>& nodes);

  int num_nodes() const;
  Eigen::Vector3d NodePosition(int node) const;  // world, m
  Eigen::Vector3d NodeVelocity(int node) const;  // world, m/s
  const SoftMesh& mesh() const { return mesh_; }

  // Whether any of the body's contacts of the last step (its nodes' and
  // faces' with rigid bodies and multibody links) is with an object for
  // which `is_it` is true.
  bool Touches(const std::function<bool(const btCollisionObject*)>& is_it) const;

  // The object frame that best fits the nodes to their rest positions (the
  // rotation of the polar decomposition of their covariance: shape
  // matching), in the world.
  Eigen::Isometry3d FittedPose() const;
  // [v; w]: the nodes' mean velocity and the angular velocity that best
  // explains theirs about their centroid, world.
  Eigen::Matrix<double, 6, 1> FittedTwist() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
  SoftMesh mesh_;
};

}  // namespace sail::server
