// Bullet's deformable-solver headers (btReducedVector, inlined here) trip
// GCC's -Wmaybe-uninitialized in their own code; this file holds nothing
// else, so the warning is silenced for it alone. Clang has no such warning
// group (and -Werror turns an unknown one into an error), so only GCC sees it.
#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#endif

#include "soft_body.h"

#include <BulletSoftBody/btDeformableMultiBodyDynamicsWorld.h>

#include <Eigen/SVD>
#include <algorithm>
#include <cmath>
#include <map>
#include <set>

#include "bullet_convert.h"
#include "sail/common/check.h"

namespace sail::server {

SoftMesh BuildSoftMesh(const worlds::SoftSpec& soft, const Eigen::Vector3d& size_m) {
  const int nx = soft.nodes[0], ny = soft.nodes[1], nz = soft.nodes[2];
  SAIL_THROW_UNLESS(nx >= 2 && ny >= 2 && nz >= 2, "soft mesh: at least 2 nodes along each axis");
  auto index = [nx, ny](int i, int j, int k) { return i + nx * (j + ny * k); };
  SoftMesh m;
  m.rest_m.resize(nx * ny * nz, 3);
  // The rest shape: the box, its outline narrowing towards both ends along
  // x (an ellipse's, `rounding` of the way), its top layer narrower, its
  // top lower towards the sides (a dome), and its +x end narrower and
  // thinner (`taper`). The bottom stays flat at -size_z / 2.
  for (int k = 0; k < nz; ++k)
    for (int j = 0; j < ny; ++j)
      for (int i = 0; i < nx; ++i) {
        const double u = static_cast<double>(i) / (nx - 1);
        const double v = static_cast<double>(j) / (ny - 1);
        const double w = static_cast<double>(k) / (nz - 1);
        const double taper = 1.0 - soft.taper * u;
        const double outline = std::sqrt(1.0 - soft.rounding * (2 * u - 1) * (2 * u - 1));
        const double top = 1.0 - 0.5 * soft.rounding * w;
        const double dome = 1.0 - 0.5 * soft.rounding * (2 * v - 1) * (2 * v - 1);
        m.rest_m.row(index(i, j, k)) << (u - 0.5) * size_m.x(),
            (v - 0.5) * size_m.y() * taper * outline * top,
            -size_m.z() / 2 + w * size_m.z() * taper * dome;
      }
  // Six tetrahedra per cell along the paths from its corner (0,0,0) to
  // (1,1,1), one per order of the three axes (Kuhn's split).
  const std::array<std::array<int, 3>, 6> orders = {
      {{0, 1, 2}, {0, 2, 1}, {1, 0, 2}, {1, 2, 0}, {2, 0, 1}, {2, 1, 0}}};
  // Orders that are odd permutations of (x, y, z) make tetrahedra of the
  // other handedness; every tetrahedron must keep its order's sign, or the
  // rest shape folds (a rounding too strong for the nodes across it).
  const std::array<double, 6> handedness = {1, -1, -1, 1, 1, -1};
  for (int k = 0; k + 1 < nz; ++k)
    for (int j = 0; j + 1 < ny; ++j)
      for (int i = 0; i + 1 < nx; ++i)
        for (size_t o = 0; o < orders.size(); ++o) {
          const auto& order = orders[o];
          std::array<int, 3> at = {i, j, k};
          std::array<int, 4> t{};
          t[0] = index(at[0], at[1], at[2]);
          for (int s = 0; s < 3; ++s) {
            ++at[static_cast<size_t>(order[static_cast<size_t>(s)])];
            t[static_cast<size_t>(s) + 1] = index(at[0], at[1], at[2]);
          }
          const Eigen::Vector3d a = m.rest_m.row(t[0]);
          const double volume = (Eigen::Vector3d(m.rest_m.row(t[1])) - a)
                                    .cross(Eigen::Vector3d(m.rest_m.row(t[2])) - a)
                                    .dot(Eigen::Vector3d(m.rest_m.row(t[3])) - a);
          SAIL_THROW_UNLESS(volume * handedness[o] > 0, "soft mesh: the rest shape folds in cell ("
                                                            << i << ", " << j << ", " << k
                                                            << "); use less rounding or taper");
          m.tetrahedra.push_back(t);
        }
  // Boundary triangles: the tetrahedra's faces that only one of them has,
  // each wound so that its normal points away from its tetrahedron's fourth
  // node. A std::map keeps them in one order on every machine.
  std::map<std::array<int, 3>, std::pair<std::array<int, 3>, int>> seen;
  for (const auto& t : m.tetrahedra)
    for (int opposite = 0; opposite < 4; ++opposite) {
      std::array<int, 3> f{};
      for (int c = 0, n = 0; c < 4; ++c)
        if (c != opposite) f[static_cast<size_t>(n++)] = t[static_cast<size_t>(c)];
      const Eigen::Vector3d a = m.rest_m.row(f[0]), b = m.rest_m.row(f[1]), c = m.rest_m.row(f[2]);
      const Eigen::Vector3d d = m.rest_m.row(t[static_cast<size_t>(opposite)]);
      if ((b - a).cross(c - a).dot(a - d) < 0) std::swap(f[1], f[2]);
      std::array<int, 3> key = f;
      std::sort(key.begin(), key.end());
      auto [it, fresh] = seen.try_emplace(key, f, 0);
      ++it->second.second;
      (void)fresh;
    }
  for (const auto& [key, face] : seen)
    if (face.second == 1) m.faces.push_back(face.first);
  return m;
}

namespace {

// The soft body of `mesh` at `pose`, configured but not yet in a world.
std::unique_ptr<btSoftBody> MakeTetraBody(const std::string& name, const SoftMesh& mesh,
                                          const Eigen::Isometry3d& pose, double mass_kg,
                                          double friction, DeformableForces* forces) {
  SAIL_THROW_UNLESS(forces != nullptr,
                    "soft object '" << name << "' needs a deformable physics world");
  btDeformableMultiBodyDynamicsWorld* dw = forces->world();
  const auto n = static_cast<int>(mesh.rest_m.rows());
  std::vector<btVector3> x;
  for (int i = 0; i < n; ++i)
    x.push_back(ToBt(Eigen::Vector3d(pose * mesh.rest_m.row(i).transpose())));
  auto b = std::make_unique<btSoftBody>(&dw->getWorldInfo(), n, x.data(), nullptr);
  // Springs along every tetrahedron's edges, each once.
  std::set<std::pair<int, int>> edges;
  for (const auto& t : mesh.tetrahedra) {
    b->appendTetra(t[0], t[1], t[2], t[3]);
    for (int p = 0; p < 4; ++p)
      for (int q = p + 1; q < 4; ++q)
        edges.insert(std::minmax(t[static_cast<size_t>(p)], t[static_cast<size_t>(q)]));
  }
  for (const auto& [p, q] : edges) b->appendLink(p, q, nullptr, /*bcheckexist=*/false);
  for (const auto& f : mesh.faces) b->appendFace(f[0], f[1], f[2]);
  // The deformable solver updates each tetrahedron's deformation every step
  // (from its rest shape's inverse), whatever forces act.
  b->initializeDmInverse();
  b->m_tetraScratches.resize(b->m_tetras.size());
  b->m_tetraScratchesTn.resize(b->m_tetras.size());
  b->setTotalMass(mass_kg);
  b->getCollisionShape()->setMargin(0.002);
  b->m_cfg.kKHR = 1;  // contact hardness with kinematic and rigid bodies
  b->m_cfg.kCHR = 1;
  b->m_cfg.kDF = friction;
  // Node contacts with rigid bodies (the table and the container hold it by
  // its nodes), face contacts with multibody links (the fingers), and
  // vertex-face contacts with other soft objects (two pieces in one box
  // lie side by side, not through each other).
  b->m_cfg.collisions = btSoftBody::fCollision::SDF_RD | btSoftBody::fCollision::SDF_RDN |
                        btSoftBody::fCollision::SDF_MDF | btSoftBody::fCollision::VF_DD;
  b->setCollisionFlags(0);
  b->setSelfCollision(false);
  b->setActivationState(DISABLE_DEACTIVATION);
  return b;
}

}  // namespace

SoftBody::SoftBody(const std::string& name, const worlds::SoftSpec& soft, SoftMesh mesh,
                   const Eigen::Isometry3d& pose, double mass_kg, double friction,
                   DeformableForces* forces)
    : DeformableBody(MakeTetraBody(name, mesh, pose, mass_kg, friction, forces), forces,
                     {soft.elastic_stiffness, soft.damping_stiffness, -1.0},
                     "soft object '" + name + "'"),
      mesh_(std::move(mesh)),
      rest_centroid_(mesh_.rest_m.colwise().mean().transpose()) {}

Eigen::Isometry3d SoftBody::FittedPose() const {
  const int n = num_nodes();
  Eigen::Vector3d centroid = Eigen::Vector3d::Zero();
  for (int i = 0; i < n; ++i) centroid += NodePosition(i);
  centroid /= n;
  Eigen::Matrix3d covariance = Eigen::Matrix3d::Zero();
  for (int i = 0; i < n; ++i)
    covariance += (NodePosition(i) - centroid) *
                  (mesh_.rest_m.row(i).transpose() - rest_centroid_).transpose();
  const Eigen::JacobiSVD<Eigen::Matrix3d> svd(covariance,
                                              Eigen::ComputeFullU | Eigen::ComputeFullV);
  Eigen::Matrix3d d = Eigen::Matrix3d::Identity();
  d(2, 2) = (svd.matrixU() * svd.matrixV().transpose()).determinant() < 0 ? -1.0 : 1.0;
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
  pose.linear() = svd.matrixU() * d * svd.matrixV().transpose();
  pose.translation() = centroid - pose.linear() * rest_centroid_;
  return pose;
}

Eigen::Matrix<double, 6, 1> SoftBody::FittedTwist() const {
  const int n = num_nodes();
  Eigen::Vector3d centroid = Eigen::Vector3d::Zero(), v = Eigen::Vector3d::Zero();
  for (int i = 0; i < n; ++i) {
    centroid += NodePosition(i);
    v += NodeVelocity(i);
  }
  centroid /= n;
  v /= n;
  // w from L = I w about the centroid (equal node masses).
  Eigen::Matrix3d inertia = Eigen::Matrix3d::Zero();
  Eigen::Vector3d momentum = Eigen::Vector3d::Zero();
  for (int i = 0; i < n; ++i) {
    const Eigen::Vector3d r = NodePosition(i) - centroid;
    inertia += r.squaredNorm() * Eigen::Matrix3d::Identity() - r * r.transpose();
    momentum += r.cross(NodeVelocity(i) - v);
  }
  Eigen::Matrix<double, 6, 1> twist;
  twist << v, inertia.ldlt().solve(momentum);
  return twist;
}

}  // namespace sail::server
