#include "mesh_lod.h"

#include <meshoptimizer.h>

#include <algorithm>
#include <array>
#include <cstring>
#include <unordered_map>

#include "sail/common/check.h"

namespace sail::server {
namespace {

void Weld(const RenderMesh& m, std::vector<RenderVertex>* unique, std::vector<uint32_t>* indices) {
  struct Key {
    std::array<uint32_t, 12> bits;
    bool operator==(const Key& o) const { return bits == o.bits; }
  };
  struct Hash {
    size_t operator()(const Key& k) const {
      size_t h = 1469598103934665603ull;
      for (uint32_t b : k.bits) h = (h ^ b) * 1099511628211ull;
      return h;
    }
  };
  std::unordered_map<Key, uint32_t, Hash> index_of;
  index_of.reserve(m.vertices.size());
  indices->reserve(m.vertices.size());
  for (const RenderVertex& v : m.vertices) {
    Key k;
    static_assert(sizeof(RenderVertex) == sizeof(k.bits), "RenderVertex is 12 floats");
    std::memcpy(k.bits.data(), &v, sizeof(v));
    const auto [it, added] = index_of.emplace(k, static_cast<uint32_t>(unique->size()));
    if (added) unique->push_back(v);
    indices->push_back(it->second);
  }
}

void BoundingSphere(IndexedMesh* m) {
  Eigen::Vector3f lo = Eigen::Vector3f::Constant(1e30f), hi = -lo;
  for (const RenderVertex& v : m->vertices) {
    const Eigen::Map<const Eigen::Vector3f> p(v.position);
    lo = lo.cwiseMin(p);
    hi = hi.cwiseMax(p);
  }
  m->centre = m->vertices.empty() ? Eigen::Vector3f::Zero() : Eigen::Vector3f(0.5f * (lo + hi));
  m->radius_m = 0.0f;
  for (const RenderVertex& v : m->vertices)
    m->radius_m =
        std::max(m->radius_m, (Eigen::Map<const Eigen::Vector3f>(v.position) - m->centre).norm());
}

}  // namespace

IndexedMesh BuildIndexedMesh(const RenderMesh& mesh, size_t min_triangles,
                             double max_error_fraction) {
  SAIL_THROW_UNLESS(mesh.vertices.size() % 3 == 0,
                    "render mesh has " << mesh.vertices.size() << " vertices, not whole triangles");
  IndexedMesh m;
  Weld(mesh, &m.vertices, &m.indices);
  BoundingSphere(&m);
  m.levels.push_back(MeshLevel{0, static_cast<uint32_t>(m.indices.size()), 0.0});
  if (m.vertices.empty()) return m;

  // Each level is simplified from the original (not from the level before),
  // to half the previous level's triangles with an error cap; meshoptimizer
  // reports errors relative to the mesh's extent.
  const std::vector<uint32_t> original = m.indices;
  const float* positions = m.vertices[0].position;
  const float extent_m = meshopt_simplifyScale(positions, m.vertices.size(), sizeof(RenderVertex));
  std::vector<uint32_t> simplified(original.size());
  size_t previous = original.size();
  while (previous * 7 / 10 / 3 >= min_triangles) {
    const size_t target = previous * 7 / 10 / 3 * 3;
    float error = 0.0f;
    const size_t n = meshopt_simplify(simplified.data(), original.data(), original.size(),
                                      positions, m.vertices.size(), sizeof(RenderVertex), target,
                                      static_cast<float>(max_error_fraction), 0, &error);
    // Stalled (the error cap or the mesh's topology stops it) or too coarse.
    if (n == 0 || n > previous * 19 / 20 || n / 3 < min_triangles) break;
    // Errors never decrease with the level (ChooseLevel relies on it).
    const double error_m = std::max(m.levels.back().error_m, static_cast<double>(error) * extent_m);
    m.levels.push_back(
        MeshLevel{static_cast<uint32_t>(m.indices.size()), static_cast<uint32_t>(n), error_m});
    m.indices.insert(m.indices.end(), simplified.begin(),
                     simplified.begin() + static_cast<std::ptrdiff_t>(n));
    previous = n;
  }
  return m;
}

size_t ChooseLevel(const IndexedMesh& mesh, double max_error_m) {
  size_t level = 0;
  while (level + 1 < mesh.levels.size() && mesh.levels[level + 1].error_m <= max_error_m) ++level;
  return level;
}

}  // namespace sail::server
