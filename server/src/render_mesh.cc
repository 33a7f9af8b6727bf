#include "render_mesh.h"

#include <assimp/postprocess.h>
#include <assimp/scene.h>

#include <assimp/Importer.hpp>
#include <cmath>

#include "sail/common/check.h"

namespace sail::server {
namespace {

using Kind = worlds::ShapeSpec::Kind;

void Push(RenderMesh* m, const Eigen::Vector3d& p, const Eigen::Vector3d& n, double u = 0,
          double v = 0) {
  RenderVertex r;
  for (int i = 0; i < 3; ++i) {
    r.position[i] = static_cast<float>(p[i]);
    r.normal[i] = static_cast<float>(n[i]);
  }
  r.uv[0] = static_cast<float>(u);
  r.uv[1] = static_cast<float>(v);
  for (float& c : r.color) c = 1.0f;
  m->vertices.push_back(r);
}

void Quad(RenderMesh* m, const Eigen::Vector3d& a, const Eigen::Vector3d& b,
          const Eigen::Vector3d& c, const Eigen::Vector3d& d, const Eigen::Vector3d& n) {
  // a b c d counter-clockwise seen from the normal's side; UVs in metres.
  const Eigen::Vector3d eu = (b - a), ev = (d - a);
  const double lu = eu.norm(), lv = ev.norm();
  Push(m, a, n, 0, 0);
  Push(m, b, n, lu, 0);
  Push(m, c, n, lu, lv);
  Push(m, a, n, 0, 0);
  Push(m, c, n, lu, lv);
  Push(m, d, n, 0, lv);
}

void Box(RenderMesh* m, const Eigen::Vector3d& size) {
  const Eigen::Vector3d h = size / 2;
  for (int axis = 0; axis < 3; ++axis) {
    for (int sign = -1; sign <= 1; sign += 2) {
      Eigen::Vector3d n = Eigen::Vector3d::Zero();
      n[axis] = sign;
      const int u = (axis + 1) % 3, v = (axis + 2) % 3;
      Eigen::Vector3d du = Eigen::Vector3d::Zero(), dv = Eigen::Vector3d::Zero();
      du[u] = h[u];
      dv[v] = h[v];
      if (sign < 0) std::swap(du, dv);
      const Eigen::Vector3d c = n.cwiseProduct(h);
      Quad(m, c - du - dv, c + du - dv, c + du + dv, c - du + dv, n);
    }
  }
}

// A tube wall between heights z0 and z1 at radius r, normals outward (or inward).
void Tube(RenderMesh* m, double r, double z0, double z1, bool inward, int segments) {
  for (int k = 0; k < segments; ++k) {
    const double a0 = 2 * M_PI * k / segments, a1 = 2 * M_PI * (k + 1) / segments;
    const Eigen::Vector3d n0(std::cos(a0), std::sin(a0), 0), n1(std::cos(a1), std::sin(a1), 0);
    const double s = inward ? -1.0 : 1.0;
    const Eigen::Vector3d p00 = r * n0 + Eigen::Vector3d(0, 0, z0),
                          p10 = r * n1 + Eigen::Vector3d(0, 0, z0);
    const Eigen::Vector3d p01 = r * n0 + Eigen::Vector3d(0, 0, z1),
                          p11 = r * n1 + Eigen::Vector3d(0, 0, z1);
    if (inward) {
      Push(m, p00, s * n0), Push(m, p11, s * n1), Push(m, p10, s * n1);
      Push(m, p00, s * n0), Push(m, p01, s * n0), Push(m, p11, s * n1);
    } else {
      Push(m, p00, n0), Push(m, p10, n1), Push(m, p11, n1);
      Push(m, p00, n0), Push(m, p11, n1), Push(m, p01, n0);
    }
  }
}

// An annulus (or disk when r_in = 0) at height z facing up or down.
void Ring(RenderMesh* m, double r_in, double r_out, double z, bool up, int segments) {
  const Eigen::Vector3d n(0, 0, up ? 1 : -1);
  for (int k = 0; k < segments; ++k) {
    const double a0 = 2 * M_PI * k / segments, a1 = 2 * M_PI * (k + 1) / segments;
    const Eigen::Vector3d i0(r_in * std::cos(a0), r_in * std::sin(a0), z),
        i1(r_in * std::cos(a1), r_in * std::sin(a1), z);
    const Eigen::Vector3d o0(r_out * std::cos(a0), r_out * std::sin(a0), z),
        o1(r_out * std::cos(a1), r_out * std::sin(a1), z);
    if (up) {
      Push(m, i0, n), Push(m, o0, n), Push(m, o1, n);
      if (r_in > 0) Push(m, i0, n), Push(m, o1, n), Push(m, i1, n);
    } else {
      Push(m, i0, n), Push(m, o1, n), Push(m, o0, n);
      if (r_in > 0) Push(m, i0, n), Push(m, i1, n), Push(m, o1, n);
    }
  }
}

void Sphere(RenderMesh* m, double r, int rings, int segments) {
  auto point = [&](int i, int k) {
    const double th = M_PI * i / rings, ph = 2 * M_PI * k / segments;
    return Eigen::Vector3d(std::sin(th) * std::cos(ph), std::sin(th) * std::sin(ph), std::cos(th));
  };
  for (int i = 0; i < rings; ++i) {
    for (int k = 0; k < segments; ++k) {
      const Eigen::Vector3d a = point(i, k), b = point(i + 1, k), c = point(i + 1, k + 1),
                            d = point(i, k + 1);
      Push(m, r * a, a), Push(m, r * b, b), Push(m, r * c, c);
      Push(m, r * a, a), Push(m, r * c, c), Push(m, r * d, d);
    }
  }
}

}  // namespace

RenderMesh LoadRenderMesh(const std::string& path, double scale) {
  Assimp::Importer importer;
  const aiScene* scene =
      importer.ReadFile(path, aiProcess_Triangulate | aiProcess_GenSmoothNormals);
  SAIL_THROW_UNLESS(scene != nullptr,
                    "mesh '" << path << "' cannot be read: " << importer.GetErrorString());
  RenderMesh out;
  for (unsigned i = 0; i < scene->mNumMeshes; ++i) {
    const aiMesh* mesh = scene->mMeshes[i];
    for (unsigned f = 0; f < mesh->mNumFaces; ++f) {
      if (mesh->mFaces[f].mNumIndices != 3) continue;
      for (int k = 0; k < 3; ++k) {
        const unsigned v = mesh->mFaces[f].mIndices[k];
        const aiVector3D& p = mesh->mVertices[v];
        const aiVector3D n = mesh->HasNormals() ? mesh->mNormals[v] : aiVector3D(0, 0, 1);
        Push(&out, Eigen::Vector3d(p.x, p.y, p.z) * scale, Eigen::Vector3d(n.x, n.y, n.z));
      }
    }
  }
  SAIL_THROW_UNLESS(!out.vertices.empty(), "mesh '" << path << "' has no triangles");
  return out;
}

void AppendPart(RenderMesh* into, const RenderMesh& part, const Eigen::Isometry3d& pose,
                const Eigen::Vector4f& rgba) {
  SAIL_THROW_UNLESS(rgba.allFinite() && rgba.minCoeff() >= 0.0f && rgba.maxCoeff() <= 1.0f,
                    "render mesh colour must lie in [0, 1], got " << rgba.transpose());
  into->vertices.reserve(into->vertices.size() + part.vertices.size());
  for (const RenderVertex& v : part.vertices) {
    RenderVertex r = v;
    const Eigen::Vector3d p = pose * Eigen::Vector3d(v.position[0], v.position[1], v.position[2]);
    const Eigen::Vector3d n =
        pose.linear() * Eigen::Vector3d(v.normal[0], v.normal[1], v.normal[2]);
    for (int i = 0; i < 3; ++i) {
      r.position[i] = static_cast<float>(p[i]);
      r.normal[i] = static_cast<float>(n[i]);
    }
    for (int i = 0; i < 4; ++i) r.color[i] = v.color[i] * rgba[i];
    into->vertices.push_back(r);
  }
}

RenderMesh ShapeRenderMesh(const worlds::ShapeSpec& s) {
  RenderMesh m;
  const int segments = 24;
  switch (s.kind) {
    case Kind::kBox:
      Box(&m, s.box_size_m);
      break;
    case Kind::kSphere:
      Sphere(&m, s.radius_m, 12, 20);
      break;
    case Kind::kCylinder:
      Tube(&m, s.radius_m, -s.length_m / 2, s.length_m / 2, false, segments);
      Ring(&m, 0, s.radius_m, s.length_m / 2, true, segments);
      Ring(&m, 0, s.radius_m, -s.length_m / 2, false, segments);
      break;
    case Kind::kCup:
      Tube(&m, s.radius_m, 0, s.length_m, false, segments);                     // outside
      Tube(&m, s.radius_m - s.wall_m, s.wall_m, s.length_m, true, segments);    // inside
      Ring(&m, s.radius_m - s.wall_m, s.radius_m, s.length_m, true, segments);  // rim
      Ring(&m, 0, s.radius_m - s.wall_m, s.wall_m, true, segments);             // inner bottom
      Ring(&m, 0, s.radius_m, 0, false, segments);                              // underside
      break;
    case Kind::kMesh:
      return LoadRenderMesh(s.mesh_path, s.mesh_scale);
    case Kind::kBoxes:
      for (const auto& part : s.parts) {
        RenderMesh box;
        Box(&box, part.size_m);
        AppendPart(&m, box, part.pose, Eigen::Vector4f::Ones());
      }
      break;
  }
  return m;
}

}  // namespace sail::server
