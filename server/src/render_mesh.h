// CPU-side triangle meshes for the renderer: loaded through assimp (robot
// visuals) or generated from world shapes. Internal to server/.
#pragma once

#include <string>
#include <vector>

#include <Eigen/Geometry>

#include "sail/worlds/world_spec.h"

namespace sail::server {

struct RenderVertex {
  float position[3];
  float normal[3];
  float uv[2];
  float color[4];  // RGBA in [0, 1], multiplied by the drawable's colour
};

struct RenderMesh {
  std::vector<RenderVertex> vertices;  // a triangle list
  size_t triangles() const { return vertices.size() / 3; }
};

// All sub-meshes of a file, transformed by `scale`; throws sail::Error when
// assimp cannot read it.
RenderMesh LoadRenderMesh(const std::string& path, double scale = 1.0);

// Appends `part` to `into`, its positions and normals moved by `pose` and
// every vertex coloured `rgba`: the visuals of one robot link become one
// mesh (one drawable for the renderer, whatever its materials).
void AppendPart(RenderMesh* into, const RenderMesh& part, const Eigen::Isometry3d& pose,
                const Eigen::Vector4f& rgba);

// The visual of a world shape in its object frame (boxes get UVs in metres
// for textures).
RenderMesh ShapeRenderMesh(const worlds::ShapeSpec& shape);

}  // namespace sail::server
