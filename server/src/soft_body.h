// A soft object (worlds::SoftSpec) in a deformable physics world: a
// tetrahedral mesh of nodes whose edges are springs. Its rest shape and
// tetrahedra are built here; its pose is the best rigid fit of the nodes to
// their rest positions. Its anchoring, nodes and contacts are
// DeformableBody's.
#pragma once

#include <array>
#include <string>
#include <vector>

#include <Eigen/Geometry>

#include "deformable_body.h"
#include "sail/worlds/world_spec.h"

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

class SoftBody : public DeformableBody {
 public:
  // Builds `mesh` at `pose` (the object's pose this episode) with `mass_kg`
  // spread evenly over its nodes, in the world of `forces`, which must
  // outlive the body.
  SoftBody(const std::string& name, const worlds::SoftSpec& soft, SoftMesh mesh,
           const Eigen::Isometry3d& pose, double mass_kg, double friction,
           DeformableForces* forces);

  const SoftMesh& mesh() const { return mesh_; }

  // The object frame that best fits the nodes to their rest positions (the
  // rotation of the polar decomposition of their covariance: shape
  // matching), in the world.
  Eigen::Isometry3d FittedPose() const;
  // [v; w]: the nodes' mean velocity and the angular velocity that best
  // explains theirs about their centroid, world.
  Eigen::Matrix<double, 6, 1> FittedTwist() const;

 private:
  SoftMesh mesh_;
  Eigen::Vector3d rest_centroid_;  // of mesh_.rest_m, object frame
};

}  // namespace sail::server
