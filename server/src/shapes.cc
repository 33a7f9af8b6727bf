#include "sail/server/shapes.h"

#include <BulletCollision/CollisionShapes/btBoxShape.h>
#include <BulletCollision/CollisionShapes/btCompoundShape.h>
#include <BulletCollision/CollisionShapes/btConvexHullShape.h>
#include <BulletCollision/CollisionShapes/btCylinderShape.h>
#include <BulletCollision/CollisionShapes/btSphereShape.h>
#include <assimp/postprocess.h>
#include <assimp/scene.h>

#include <assimp/Importer.hpp>
#include <cmath>

#include "bullet_convert.h"
#include "sail/common/check.h"

namespace sail::server {
namespace {

using Kind = worlds::ShapeSpec::Kind;

// A compound re-centred on its centre of mass (children weighted by
// `masses`), so that the rigid body's frame is the CoM frame.
void CenterCompound(std::unique_ptr<btCompoundShape> raw, const std::vector<btScalar>& masses,
                    BuiltShape* out) {
  btTransform principal;
  btVector3 inertia;
  raw->calculatePrincipalAxisTransform(masses.data(), principal, inertia);
  btScalar total = 0;
  for (btScalar m : masses) total += m;
  auto centred = std::make_unique<btCompoundShape>();
  for (int i = 0; i < raw->getNumChildShapes(); ++i)
    centred->addChildShape(principal.inverse() * raw->getChildTransform(i), raw->getChildShape(i));
  centred->setMargin(raw->getMargin());
  out->object_to_com = ToEigen(principal);
  out->inertia_diag_per_kg = Eigen::Vector3d(inertia.x(), inertia.y(), inertia.z()) / total;
  out->shape = centred.get();
  out->owned.push_back(std::move(centred));
}

// A cup: a bottom disk and a ring of wall slabs; origin at the bottom centre.
void BuildCup(const worlds::ShapeSpec& s, double margin_m, BuiltShape* out) {
  const int segments = 16;
  auto raw = std::make_unique<btCompoundShape>();
  std::vector<btScalar> masses;
  auto bottom = std::make_unique<btCylinderShapeZ>(btVector3(s.radius_m, s.radius_m, s.wall_m / 2));
  bottom->setMargin(margin_m);
  raw->addChildShape(btTransform(btQuaternion::getIdentity(), btVector3(0, 0, s.wall_m / 2)),
                     bottom.get());
  masses.push_back(M_PI * s.radius_m * s.radius_m * s.wall_m);
  const double wall_h = s.length_m - s.wall_m;
  const double chord = 2.0 * s.radius_m * std::tan(M_PI / segments);
  for (int k = 0; k < segments; ++k) {
    const double angle = 2.0 * M_PI * k / segments;
    const double r = s.radius_m - s.wall_m / 2;
    auto slab = std::make_unique<btBoxShape>(btVector3(s.wall_m / 2, chord / 2, wall_h / 2));
    slab->setMargin(margin_m);
    raw->addChildShape(
        btTransform(btQuaternion(btVector3(0, 0, 1), angle),
                    btVector3(r * std::cos(angle), r * std::sin(angle), s.wall_m + wall_h / 2)),
        slab.get());
    masses.push_back(s.wall_m * chord * wall_h);
    out->owned.push_back(std::move(slab));
  }
  out->owned.push_back(std::move(bottom));
  raw->setMargin(margin_m);
  CenterCompound(std::move(raw), masses, out);
}

// A compound of boxes, each weighted by its volume.
void BuildBoxes(const worlds::ShapeSpec& s, double margin_m, BuiltShape* out) {
  auto raw = std::make_unique<btCompoundShape>();
  std::vector<btScalar> masses;
  for (const auto& part : s.parts) {
    auto box = std::make_unique<btBoxShape>(
        btVector3(part.size_m.x() / 2, part.size_m.y() / 2, part.size_m.z() / 2));
    box->setMargin(margin_m);
    raw->addChildShape(ToBt(part.pose), box.get());
    masses.push_back(part.size_m.prod());
    out->owned.push_back(std::move(box));
  }
  raw->setMargin(margin_m);
  CenterCompound(std::move(raw), masses, out);
}

// A mesh: one convex hull per sub-mesh (so a mesh authored as convex pieces
// keeps its concavities), scaled.
void BuildMesh(const worlds::ShapeSpec& s, double margin_m, BuiltShape* out) {
  Assimp::Importer importer;
  const aiScene* scene =
      importer.ReadFile(s.mesh_path, aiProcess_Triangulate | aiProcess_JoinIdenticalVertices);
  SAIL_THROW_UNLESS(scene != nullptr && scene->mNumMeshes > 0,
                    "mesh '" << s.mesh_path << "' cannot be read: " << importer.GetErrorString());
  auto raw = std::make_unique<btCompoundShape>();
  std::vector<btScalar> masses;
  for (unsigned m = 0; m < scene->mNumMeshes; ++m) {
    const aiMesh* mesh = scene->mMeshes[m];
    if (mesh->mNumVertices < 4) continue;
    auto hull = std::make_unique<btConvexHullShape>();
    for (unsigned v = 0; v < mesh->mNumVertices; ++v) {
      const aiVector3D& p = mesh->mVertices[v];
      hull->addPoint(btVector3(p.x, p.y, p.z) * s.mesh_scale, false);
    }
    hull->recalcLocalAabb();
    hull->optimizeConvexHull();
    hull->setMargin(margin_m);
    btVector3 lo, hi;
    hull->getAabb(btTransform::getIdentity(), lo, hi);
    const btVector3 size = hi - lo;
    masses.push_back(size.x() * size.y() * size.z());
    raw->addChildShape(btTransform::getIdentity(), hull.get());
    out->owned.push_back(std::move(hull));
  }
  SAIL_THROW_UNLESS(!masses.empty(),
                    "mesh '" << s.mesh_path << "' has no sub-mesh with 4 or more vertices");
  raw->setMargin(margin_m);
  CenterCompound(std::move(raw), masses, out);
}

}  // namespace

BuiltShape BuildShape(const worlds::ShapeSpec& s, double margin_m) {
  BuiltShape out;
  std::unique_ptr<btCollisionShape> primitive;
  switch (s.kind) {
    case Kind::kBox:
      primitive = std::make_unique<btBoxShape>(
          btVector3(s.box_size_m.x() / 2, s.box_size_m.y() / 2, s.box_size_m.z() / 2));
      break;
    case Kind::kCylinder:
      primitive =
          std::make_unique<btCylinderShapeZ>(btVector3(s.radius_m, s.radius_m, s.length_m / 2));
      break;
    case Kind::kSphere:
      primitive = std::make_unique<btSphereShape>(s.radius_m);
      break;
    case Kind::kCup:
      BuildCup(s, margin_m, &out);
      return out;
    case Kind::kMesh:
      BuildMesh(s, margin_m, &out);
      return out;
    case Kind::kBoxes:
      BuildBoxes(s, margin_m, &out);
      return out;
  }
  if (s.kind != Kind::kSphere) primitive->setMargin(margin_m);  // a sphere's margin is its radius
  btVector3 inertia;
  primitive->calculateLocalInertia(1.0, inertia);
  out.inertia_diag_per_kg = Eigen::Vector3d(inertia.x(), inertia.y(), inertia.z());
  out.shape = primitive.get();
  out.owned.push_back(std::move(primitive));
  return out;
}

}  // namespace sail::server
