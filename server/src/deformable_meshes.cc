#include "deformable_meshes.h"

#include "sail/common/check.h"

namespace sail::server {

IndexedMesh ClothMesh(int nodes_x, int nodes_y, const Eigen::Vector4d& rgba) {
  IndexedMesh m;
  const int n = nodes_x * nodes_y;
  m.vertices.resize(2 * static_cast<size_t>(n));
  for (RenderVertex& v : m.vertices) {
    v = RenderVertex{};
    for (int k = 0; k < 4; ++k) v.color[k] = static_cast<float>(rgba[k]);
  }
  const std::vector<std::array<int, 3>> front = ClothTriangles(nodes_x, nodes_y);
  for (const auto& t : front)
    for (int v : t) m.indices.push_back(static_cast<uint32_t>(v));
  for (const auto& t : front)  // the back: the same nodes' second copy, wound the other way
    for (int v : {t[0], t[2], t[1]}) m.indices.push_back(static_cast<uint32_t>(n + v));
  m.levels.push_back({0, static_cast<uint32_t>(m.indices.size()), 0.0});
  return m;
}

std::vector<std::array<int, 3>> ClothTriangles(int nodes_x, int nodes_y) {
  std::vector<std::array<int, 3>> triangles;
  for (int j = 0; j + 1 < nodes_y; ++j)
    for (int i = 0; i + 1 < nodes_x; ++i) {
      const int a = i + nodes_x * j, b = a + 1, c = a + nodes_x, d = c + 1;
      triangles.push_back({a, b, d});
      triangles.push_back({a, d, c});
    }
  return triangles;
}

IndexedMesh SoftObjectMesh(int nodes, const std::vector<std::array<int, 3>>& faces) {
  IndexedMesh m;
  m.vertices.assign(static_cast<size_t>(nodes), RenderVertex{});
  for (RenderVertex& v : m.vertices)
    for (int k = 0; k < 4; ++k) v.color[k] = 1.0f;
  for (const auto& f : faces)
    for (int v : f) m.indices.push_back(static_cast<uint32_t>(v));
  m.levels.push_back({0, static_cast<uint32_t>(m.indices.size()), 0.0});
  return m;
}

void WriteNodeVertices(const NodePositions& nodes, const std::vector<std::array<int, 3>>& triangles,
                       bool two_sided, IndexedMesh* mesh) {
  const auto n = static_cast<int>(nodes.rows());
  const int copies = two_sided ? 2 : 1;
  SAIL_THROW_UNLESS(n > 0 && mesh->vertices.size() == static_cast<size_t>(copies * n),
                    "renderer: a node-driven mesh of " << mesh->vertices.size() << " vertices for "
                                                       << n << " nodes"
                                                       << (two_sided ? " (two-sided)" : ""));
  auto p = [&nodes](int node) -> Eigen::Vector3d { return nodes.row(node).transpose(); };
  std::vector<Eigen::Vector3d> normals(static_cast<size_t>(n), Eigen::Vector3d::Zero());
  for (const std::array<int, 3>& t : triangles) {
    const Eigen::Vector3d f = (p(t[1]) - p(t[0])).cross(p(t[2]) - p(t[0]));
    for (int v : t) normals[static_cast<size_t>(v)] += f;
  }
  Eigen::Vector3d lo = p(0), hi = p(0);
  for (int v = 0; v < copies * n; ++v) {
    const int node = v % n;
    const Eigen::Vector3d x = p(node);
    lo = lo.cwiseMin(x);
    hi = hi.cwiseMax(x);
    Eigen::Vector3d normal = normals[static_cast<size_t>(node)];
    normal = normal.norm() > 0 ? normal.normalized() : Eigen::Vector3d::UnitZ();
    if (v >= n) normal = -normal;
    RenderVertex& r = mesh->vertices[static_cast<size_t>(v)];  // keeps its colour
    for (int q = 0; q < 3; ++q) {
      r.position[q] = static_cast<float>(x[q]);
      r.normal[q] = static_cast<float>(normal[q]);
    }
  }
  mesh->centre = ((lo + hi) / 2).cast<float>();
  mesh->radius_m = static_cast<float>((hi - lo).norm() / 2);
}

IndexedMesh MarksMesh(const MarkState& m) {
  IndexedMesh mesh;
  const size_t cells = m.marked.size();
  mesh.vertices.resize(4 * cells);
  for (RenderVertex& v : mesh.vertices) {
    v = RenderVertex{};
    v.normal[2] = 1.0f;
    for (int k = 0; k < 4; ++k) v.color[k] = static_cast<float>(m.color_rgba[k]);
  }
  for (uint32_t c = 0; c < cells; ++c)
    for (uint32_t k : {0u, 1u, 2u, 0u, 2u, 3u}) mesh.indices.push_back(4 * c + k);
  mesh.levels.push_back({0, static_cast<uint32_t>(mesh.indices.size()), 0.0});
  return mesh;
}

void WriteMarkVertices(const MarkState& m, double above_m, IndexedMesh* mesh) {
  SAIL_THROW_UNLESS(mesh->vertices.size() == 4 * m.marked.size(),
                    "renderer: strip '" << m.name << "' has " << m.marked.size()
                                        << " cells, its mesh " << mesh->vertices.size()
                                        << " vertices");
  const Eigen::Vector3d du = m.along() * (m.cell_along_m / 2),
                        dv = m.across() * (m.cell_across_m / 2),
                        up = Eigen::Vector3d::UnitZ() * above_m;
  for (int i = 0; i < m.cells_along; ++i)
    for (int j = 0; j < m.cells_across; ++j) {
      const size_t c = m.Cell(i, j);
      const Eigen::Vector3d centre = m.CellCentre(i, j) + up;
      const std::array<Eigen::Vector3d, 4> corners = {centre - du - dv, centre + du - dv,
                                                      centre + du + dv, centre - du + dv};
      for (size_t q = 0; q < 4; ++q) {
        const Eigen::Vector3d x = m.marked[c] ? corners[q] : centre;
        RenderVertex& r = mesh->vertices[4 * c + q];
        for (int a = 0; a < 3; ++a) r.position[a] = static_cast<float>(x[a]);
      }
    }
  mesh->centre = ((m.start_m + m.end_m) / 2).cast<float>();
  mesh->radius_m = static_cast<float>((m.end_m - m.start_m).norm() / 2 + m.width_m);
}

}  // namespace sail::server
