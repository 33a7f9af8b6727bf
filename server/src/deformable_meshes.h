// The renderer's meshes whose vertices follow the simulation: cloths and
// soft objects (a vertex per node) and strips of marks (a quad per cell).
// Internal to server/. GL-free: these build the meshes and rewrite their
// vertices in the world frame; the renderer uploads what changed.
#pragma once

#include <array>
#include <vector>

#include <Eigen/Core>

#include "mesh_lod.h"
#include "sail/server/sim_world.h"

namespace sail::server {

// Node positions in the world, one row per node (m).
using NodePositions = Eigen::Matrix<double, Eigen::Dynamic, 3, Eigen::RowMajor>;

// A cloth of nodes_x x nodes_y nodes: every grid cell two triangles, each
// face twice (front and back, wound oppositely, so back-face culling keeps
// whichever side faces the camera). Vertices: the nodes for the front, then
// again for the back, in colour `rgba`; positions come from WriteNodeVertices.
IndexedMesh ClothMesh(int nodes_x, int nodes_y, const Eigen::Vector4d& rgba);

// The front triangles of a cloth's grid (node indices, wound counter-
// clockwise seen from +z for a grid along +x and +y).
std::vector<std::array<int, 3>> ClothTriangles(int nodes_x, int nodes_y);

// A soft object of `nodes` nodes: a vertex per node, its boundary
// triangles `faces` (closed and wound outwards, so back-face culling
// applies), white (its colour is the drawable's).
IndexedMesh SoftObjectMesh(int nodes, const std::vector<std::array<int, 3>>& faces);

// Rewrites a node-driven mesh's vertex positions from `nodes` and its
// normals, area-weighted over `triangles` (a node in none faces +z); with
// `two_sided` the second half of the vertices is the nodes again with their
// normals flipped (ClothMesh). Also its bounding sphere. Precondition: the
// mesh has nodes.rows() vertices, twice as many when two-sided.
void WriteNodeVertices(const NodePositions& nodes, const std::vector<std::array<int, 3>>& triangles,
                       bool two_sided, IndexedMesh* mesh);

// A strip of marks: one quad per cell, facing up, in the strip's colour;
// positions come from WriteMarkVertices.
IndexedMesh MarksMesh(const MarkState& m);

// Rewrites a strip's quads: a marked cell is a quad `above_m` over the
// board, a wiped one collapses to a point at its centre (no pixels). Also
// the bounding sphere. Precondition: `mesh` is MarksMesh(m) of the same
// number of cells.
void WriteMarkVertices(const MarkState& m, double above_m, IndexedMesh* mesh);

}  // namespace sail::server
