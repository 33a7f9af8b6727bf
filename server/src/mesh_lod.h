// Indexed meshes with levels of detail for the renderer. Internal to server/.
//
// The software rasteriser's cost per frame follows the triangles it sets up,
// and a 128x128 camera sees a 750-triangle link as a few dozen pixels; each
// mesh therefore carries simplified versions of itself (meshoptimizer's
// edge-collapse simplifier), each with the bound on how far its surface
// departs from the original, in metres. The renderer draws the coarsest level
// whose error projects to under half a pixel.
#pragma once

#include <cstdint>
#include <vector>

#include <Eigen/Core>

#include "render_mesh.h"

namespace sail::server {

// One level: a range of the mesh's index buffer.
struct MeshLevel {
  uint32_t first_index = 0;  // into IndexedMesh::indices
  uint32_t index_count = 0;  // a multiple of 3
  double error_m = 0.0;      // geometric error against level 0; 0 for level 0
};

struct IndexedMesh {
  std::vector<RenderVertex> vertices;                // bit-identical vertices welded
  std::vector<uint32_t> indices;                     // every level's triangles, level 0 first
  std::vector<MeshLevel> levels;                     // finest first; errors increase
  Eigen::Vector3f centre = Eigen::Vector3f::Zero();  // bounding sphere, mesh frame
  float radius_m = 0.0f;
  size_t triangles(size_t level = 0) const { return levels[level].index_count / 3; }
};

// Welds bit-identical vertices of a triangle list (the rasteriser then shades
// each shared vertex once) and builds levels with about 70 %, 49 %, ... of
// the triangles (a finer ladder than halving lets the renderer pick a level
// nearer its error bound), stopping when simplification stalls, when a level would have
// fewer than `min_triangles`, or when its error exceeds `max_error_fraction`
// of the mesh's extent. Faces keep their winding (back-face culling stays
// valid); seams between differently shaded faces are kept.
IndexedMesh BuildIndexedMesh(const RenderMesh& mesh, size_t min_triangles = 12,
                             double max_error_fraction = 0.05);

// The coarsest level whose error is at most `max_error_m`.
size_t ChooseLevel(const IndexedMesh& mesh, double max_error_m);

}  // namespace sail::server
