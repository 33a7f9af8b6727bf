#include "sail/server/renderer.h"

#define GL_GLEXT_PROTOTYPES
#include <GL/glcorearb.h>

#include <algorithm>
#include <array>
#include <atomic>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <map>
#include <sstream>
#include <tuple>
#include <unordered_map>

#include "deformable_meshes.h"
#include "mesh_lod.h"
#include "render_mesh.h"
#include "sail/common/check.h"
#include "sail/server/egl_context.h"

namespace sail::server {
namespace {

using Eigen::Matrix4f;

// ------------------------------------------------------------ shaders

// Every drawable of the scene is drawn by one call per pass: a vertex
// carries its drawable's index and its own colour (a robot link's materials),
// and the drawable's pose, colour, segment id and texture layer come from the
// Scene uniform block (up to MAX_DRAWABLES per call, defined when compiling).
const char* kSceneBlock = R"(
layout(std140) uniform Scene {
  mat4 u_model[MAX_DRAWABLES];   // rigid: mat3(u_model) rotates normals
  vec4 u_color[MAX_DRAWABLES];
  ivec4 u_info[MAX_DRAWABLES];   // x segment id, y texture layer (-1: none)
};
uniform int u_first;             // the drawable index of u_model[0]
)";

const char* kVertexShader = R"(
layout(location = 0) in vec3 a_pos;
layout(location = 1) in vec3 a_normal;
layout(location = 2) in vec2 a_uv;
layout(location = 3) in uint a_drawable;
layout(location = 4) in vec4 a_color;
uniform mat4 u_view_proj;
uniform mat4 u_light_view_proj;
uniform vec3 u_light_dir;
uniform vec3 u_half;                // Blinn-Phong half vector, viewer at infinity
out vec2 v_uv;
out vec3 v_light;                   // shadow-map coordinates in [0, 1], biased
out float v_diffuse;
out float v_specular;
flat out vec4 v_color;
flat out uint v_segment;
flat out int v_layer;
void main() {
  int i = int(a_drawable) - u_first;
  vec4 w = u_model[i] * vec4(a_pos, 1.0);
  vec3 n = normalize(mat3(u_model[i]) * a_normal);
  v_uv = a_uv;
  // Lighting per vertex, the shadow per pixel. With a directional light and
  // a viewer at infinity both terms depend on the normal alone, so this
  // differs from per-pixel lighting only across curved faces, and it takes
  // a normalisation, two dot products and the squarings off every pixel.
  vec3 l = -u_light_dir;
  float nl = dot(n, l);
  v_diffuse = max(nl, 0.0);
  // Blinn-Phong exponent 32 by five squarings (pow is exp and log in software).
  float s = max(dot(n, u_half), 0.0);
  s *= s; s *= s; s *= s; s *= s; s *= s;
  v_specular = s * 0.2;
  float bias = max(0.006 * (1.0 - nl), 0.0015);  // slope-scaled against acne
  vec4 lp = u_light_view_proj * w;  // orthographic: w is 1, so the divide is exact per vertex
  v_light = lp.xyz / lp.w * 0.5 + 0.5 - vec3(0.0, 0.0, bias);
  v_color = u_color[i] * a_color;
  v_segment = uint(u_info[i].x);
  v_layer = u_info[i].y;
  gl_Position = u_view_proj * w;
})";

const char* kFragmentShader = R"(
in vec2 v_uv;
in vec3 v_light;
in float v_diffuse;
in float v_specular;
flat in vec4 v_color;
flat in uint v_segment;
flat in int v_layer;
uniform bool u_textured;
uniform sampler2DArray u_textures;
uniform sampler2DShadow u_shadow;
layout(location = 0) out vec4 o_color;
layout(location = 1) out uint o_segment;
void main() {
  vec3 base = v_color.rgb;
  // Textured drawables are drawn by calls of their own (u_textured): a
  // branch on a uniform skips the sampling for all others, and every pixel
  // of a call samples alike (derivatives need that).
  vec2 uv = v_uv * 1.5;
  if (u_textured) base *= texture(u_textures, vec3(uv, float(v_layer))).rgb;
  // Shadow map, one bilinear percentage-closer tap (four texels compared
  // by the sampler): nine taps cost a third of a 640x480 frame in software.
  vec3 p = v_light;
  float lit = texture(u_shadow, p);  // compares p.z, already biased
  if (p.z > 1.0 || p.x < 0.0 || p.x > 1.0 || p.y < 0.0 || p.y > 1.0) lit = 1.0;
  o_color = vec4(base * (0.35 + 0.65 * v_diffuse * lit) + vec3(v_specular * lit), 1.0);
  o_segment = v_segment;
})";

const char* kShadowVertexShader = R"(
layout(location = 0) in vec3 a_pos;
layout(location = 3) in uint a_drawable;
uniform mat4 u_light_view_proj;
void main() {
  gl_Position = u_light_view_proj * u_model[int(a_drawable) - u_first] * vec4(a_pos, 1.0);
})";

const char* kShadowFragmentShader = R"(
void main() {})";

GLuint Compile(GLenum type, const std::vector<const char*>& sources) {
  const GLuint s = glCreateShader(type);
  glShaderSource(s, static_cast<GLsizei>(sources.size()), sources.data(), nullptr);
  glCompileShader(s);
  GLint ok = 0;
  glGetShaderiv(s, GL_COMPILE_STATUS, &ok);
  if (!ok) {
    char log[2048];
    glGetShaderInfoLog(s, sizeof log, nullptr, log);
    SAIL_THROW("renderer: shader does not compile: " << log);
  }
  return s;
}

// A program whose vertex shader sees the Scene block with `max_drawables`
// entries, bound to uniform-buffer binding 0.
GLuint Link(const char* vs, const char* fs, int max_drawables) {
  const std::string header =
      "#version 330 core\n#define MAX_DRAWABLES " + std::to_string(max_drawables) + "\n";
  const GLuint p = glCreateProgram();
  const GLuint v = Compile(GL_VERTEX_SHADER, {header.c_str(), kSceneBlock, vs}),
               f = Compile(GL_FRAGMENT_SHADER, {header.c_str(), fs});
  glAttachShader(p, v);
  glAttachShader(p, f);
  glLinkProgram(p);
  glDeleteShader(v);
  glDeleteShader(f);
  GLint ok = 0;
  glGetProgramiv(p, GL_LINK_STATUS, &ok);
  if (!ok) {
    char log[2048];
    glGetProgramInfoLog(p, sizeof log, nullptr, log);
    SAIL_THROW("renderer: shaders do not link: " << log);
  }
  const GLuint block = glGetUniformBlockIndex(p, "Scene");
  SAIL_THROW_UNLESS(block != GL_INVALID_INDEX, "renderer: no Scene uniform block");
  glUniformBlockBinding(p, block, 0);
  return p;
}

// ------------------------------------------------------------ matrices

Matrix4f ToGl(const Eigen::Isometry3d& t) { return t.matrix().cast<float>(); }

// OpenGL projection for pinhole intrinsics in an optical frame (x right,
// y down, z forward) seen through a GL eye frame (x right, y up, z back).
Matrix4f Projection(const CameraModel& c) {
  const double w = c.width_px, h = c.height_px, n = c.near_m, f = c.far_m;
  Matrix4f p = Matrix4f::Zero();
  p(0, 0) = static_cast<float>(2 * c.fx / w);
  p(0, 2) = static_cast<float>(1 - 2 * c.cx / w);
  p(1, 1) = static_cast<float>(2 * c.fy / h);
  p(1, 2) = static_cast<float>(2 * c.cy / h - 1);
  p(2, 2) = static_cast<float>(-(f + n) / (f - n));
  p(2, 3) = static_cast<float>(-2 * f * n / (f - n));
  p(3, 2) = -1.0f;
  return p;
}

Matrix4f View(const CameraModel& c) {
  Eigen::Matrix4d flip = Eigen::Matrix4d::Identity();
  flip(1, 1) = -1;
  flip(2, 2) = -1;
  return (flip * c.pose.inverse().matrix()).cast<float>();
}

// A directional light's view-projection covering a cube of `half_m` around `centre`.
Matrix4f LightViewProjection(const Eigen::Vector3d& direction, const Eigen::Vector3d& centre,
                             double half_m) {
  const Eigen::Vector3d d = direction.normalized();
  const Eigen::Vector3d eye = centre - d * 3.0;
  Eigen::Vector3d up = std::abs(d.z()) > 0.9 ? Eigen::Vector3d::UnitY() : Eigen::Vector3d::UnitZ();
  const Eigen::Vector3d x = d.cross(up).normalized(), y = x.cross(d);
  Eigen::Matrix4d view = Eigen::Matrix4d::Identity();
  view.block<1, 3>(0, 0) = x.transpose();
  view.block<1, 3>(1, 0) = y.transpose();
  view.block<1, 3>(2, 0) = -d.transpose();
  view.block<3, 1>(0, 3) = -view.block<3, 3>(0, 0) * eye;
  const double n = 0.1, f = 6.0;
  Eigen::Matrix4d ortho = Eigen::Matrix4d::Identity();
  ortho(0, 0) = 1.0 / half_m;
  ortho(1, 1) = 1.0 / half_m;
  ortho(2, 2) = -2.0 / (f - n);
  ortho(2, 3) = -(f + n) / (f - n);
  return (ortho * view).cast<float>();
}

// ------------------------------------------------------------ textures

std::vector<uint8_t> WoodTexture(int size) {
  std::vector<uint8_t> t(static_cast<size_t>(size * size * 3));
  for (int y = 0; y < size; ++y) {
    for (int x = 0; x < size; ++x) {
      const double u = static_cast<double>(x) / size, v = static_cast<double>(y) / size;
      // Periodic in u and v (integer frequencies), so the texture tiles without seams.
      const double tau = 2 * M_PI;
      const double grain = 0.5 + 0.5 * std::sin(tau * 7 * v + 0.5 * std::sin(tau * u) +
                                                0.25 * std::sin(tau * (3 * u + v)));
      const double fine = 0.5 + 0.5 * std::sin(tau * (33 * v + 2 * u));
      const double k = 0.78 + 0.16 * grain + 0.06 * fine;
      uint8_t* p = &t[static_cast<size_t>((y * size + x) * 3)];
      p[0] = static_cast<uint8_t>(std::min(255.0, 255 * k));
      p[1] = static_cast<uint8_t>(std::min(255.0, 235 * k));
      p[2] = static_cast<uint8_t>(std::min(255.0, 215 * k));
    }
  }
  return t;
}

std::vector<uint8_t> CheckerTexture(int size) {
  std::vector<uint8_t> t(static_cast<size_t>(size * size * 3));
  for (int y = 0; y < size; ++y)
    for (int x = 0; x < size; ++x) {
      const uint8_t c = ((x / (size / 8)) + (y / (size / 8))) % 2 ? 255 : 170;
      for (int k = 0; k < 3; ++k) t[static_cast<size_t>((y * size + x) * 3 + k)] = c;
    }
  return t;
}

// Texture layers of equal size as one mipmapped 2D array (layer = index).
GLuint UploadTextureArray(const std::vector<std::vector<uint8_t>>& layers, int size) {
  GLuint tex = 0;
  glGenTextures(1, &tex);
  glBindTexture(GL_TEXTURE_2D_ARRAY, tex);
  glTexImage3D(GL_TEXTURE_2D_ARRAY, 0, GL_RGB8, size, size, static_cast<GLsizei>(layers.size()), 0,
               GL_RGB, GL_UNSIGNED_BYTE, nullptr);
  for (size_t i = 0; i < layers.size(); ++i)
    glTexSubImage3D(GL_TEXTURE_2D_ARRAY, 0, 0, 0, static_cast<GLint>(i), size, size, 1, GL_RGB,
                    GL_UNSIGNED_BYTE, layers[i].data());
  glGenerateMipmap(GL_TEXTURE_2D_ARRAY);
  glTexParameteri(GL_TEXTURE_2D_ARRAY, GL_TEXTURE_MIN_FILTER, GL_LINEAR_MIPMAP_LINEAR);
  glTexParameteri(GL_TEXTURE_2D_ARRAY, GL_TEXTURE_MAG_FILTER, GL_LINEAR);
  glTexParameteri(GL_TEXTURE_2D_ARRAY, GL_TEXTURE_WRAP_S, GL_REPEAT);
  glTexParameteri(GL_TEXTURE_2D_ARRAY, GL_TEXTURE_WRAP_T, GL_REPEAT);
  return tex;
}

// A vertex of the scene buffer: a mesh vertex and the drawable it belongs to.
struct SceneVertex {
  float position[3];
  float normal[3];
  float uv[2];
  uint32_t drawable;
  uint8_t color[4];  // RGBA8, normalised by the vertex fetch
};

// A mesh vertex as the scene's vertex buffer holds it, tagged with its
// drawable; colours to RGBA8.
SceneVertex ToSceneVertex(const RenderVertex& v, size_t drawable) {
  SceneVertex s;
  std::memcpy(s.position, v.position, sizeof s.position);
  std::memcpy(s.normal, v.normal, sizeof s.normal);
  std::memcpy(s.uv, v.uv, sizeof s.uv);
  s.drawable = static_cast<uint32_t>(drawable);
  for (int k = 0; k < 4; ++k)
    s.color[k] = static_cast<uint8_t>(std::lround(255.0f * std::clamp(v.color[k], 0.f, 1.f)));
  return s;
}

// Where a drawable's pose comes from each frame.
enum class Source { kFixed, kRobotLink, kObject, kSoftObject, kArticulationLink, kCloth, kMarks };

struct Drawable {
  int mesh = 0;              // into Impl::meshes
  uint32_t base_index = 0;   // where its copy of the mesh's indices starts in the scene buffer
  uint32_t base_vertex = 0;  // where its vertices start (a cloth's are rewritten every frame)
  Eigen::Vector4f color{0.7f, 0.7f, 0.7f, 1.0f};
  int texture = -1;  // texture layer
  uint16_t segment = 0;
  bool casts_shadow = true;  // the floor, lowest of all, shadows nothing
  Source source = Source::kFixed;
  int index = 0;     // robot, object or articulation index
  std::string link;  // robot or articulation link
  Eigen::Isometry3d local =
      Eigen::Isometry3d::Identity();  // visual origin in the link, or the fixed pose
};

// One drawable's entry of the Scene block, as std140 lays it out in three arrays.
struct DrawableData {
  Matrix4f model;
  Eigen::Vector4f color;
  std::array<int32_t, 4> info;
};
// Bytes of the Scene block per drawable: a mat4, a vec4 and an ivec4.
constexpr size_t kBlockBytesPerDrawable =
    sizeof(Matrix4f) + sizeof(Eigen::Vector4f) + sizeof(std::array<int32_t, 4>);
static_assert(kBlockBytesPerDrawable == 96, "std140: mat4 64 + vec4 16 + ivec4 16 bytes");

struct Target {
  GLuint fbo = 0, color = 0, segment = 0, depth = 0;
};

// How a pass chooses levels of detail and culls: a perspective camera
// (metres -> pixels shrinks with distance, frustum planes) or the light's
// orthographic shadow map (a fixed number of texels per metre).
struct PassView {
  bool perspective = true;
  Eigen::Isometry3d world_to_camera = Eigen::Isometry3d::Identity();  // optical frame
  double focal_px = 0.0, near_m = 0.0, far_m = 0.0;
  std::array<Eigen::Vector3d, 4> side_normals;  // inward, through the optical centre
  double texels_per_m = 0.0;                    // orthographic
};

PassView CameraPassView(const CameraModel& c) {
  PassView v;
  v.world_to_camera = c.pose.inverse();
  v.focal_px = std::max(c.fx, c.fy);
  v.near_m = c.near_m;
  v.far_m = c.far_m;
  // The frustum's side planes: x / z within [-cx / fx, (w - cx) / fx], same for y.
  v.side_normals = {Eigen::Vector3d(c.fx, 0, c.cx).normalized(),
                    Eigen::Vector3d(-c.fx, 0, c.width_px - c.cx).normalized(),
                    Eigen::Vector3d(0, c.fy, c.cy).normalized(),
                    Eigen::Vector3d(0, -c.fy, c.height_px - c.cy).normalized()};
  return v;
}

}  // namespace

Eigen::Vector3d CameraModel::Project(const Eigen::Vector3d& world_point) const {
  const Eigen::Vector3d p = pose.inverse() * world_point;
  return {fx * p.x() / p.z() + cx, fy * p.y() / p.z() + cy, p.z()};
}

// Renderers built so far in this process (SetSoftwareRenderThreads must
// come first).
static std::atomic<int> renderers_built{0};

struct Renderer::Impl {
  EglContext egl;
  RendererOptions options;
  GLuint program = 0, shadow_program = 0;
  GLuint vao = 0, vbo = 0, ibo = 0, ubo = 0;
  int max_drawables = 0;  // per call, as the Scene block holds
  std::vector<IndexedMesh> meshes;
  std::vector<size_t> cloth_drawables;            // drawables of kind kCloth, in cloth order
  std::vector<NodePositions> cloth_positions;     // last drawn
  std::vector<size_t> soft_drawables;             // drawables of kind kSoftObject, in object order
  std::vector<NodePositions> soft_positions;      // last drawn
  std::vector<size_t> mark_drawables;             // drawables of kind kMarks, in marks order
  std::vector<MarkState> marks_drawn;             // as last drawn
  std::map<std::string, RenderMesh> file_meshes;  // by path@scale
  std::map<std::string, int> mesh_by_key;         // a link's visuals -> into meshes
  std::vector<Drawable> drawables;
  GLuint textures = 0;  // array: 0 wood, 1 checker
  std::vector<worlds::CameraSpec> cameras;
  std::map<std::pair<int, int>, Target> targets;
  GLuint shadow_fbo = 0, shadow_map = 0;
  // Shadow map side: about the largest camera's, within [128, 1024]; the
  // shadow pass is a large share of a small frame's cost in software.
  int shadow_size = 512;
  double shadow_half_m = 2.0;
  Eigen::Vector3d light_dir{-0.35, 0.25, -1.0};
  Eigen::Vector3d scene_centre{0, 0, 0};
  size_t triangles = 0;
  // The shadow map is redrawn only when a drawable moved since it was drawn
  // (shadow_data holds the entries it was drawn with; empty before the
  // first): every camera of the same tick shares it.
  std::vector<DrawableData> data, shadow_data;
  RenderStats stats;
  // Per pass, reused.
  std::vector<GLsizei> counts;
  std::vector<const void*> offsets;
  std::vector<uint8_t> block;
  std::vector<uint8_t> rgba;
  std::vector<float> depth;
  std::vector<uint16_t> segment;

  int AddMesh(const RenderMesh& m) {
    meshes.push_back(BuildIndexedMesh(m));
    return static_cast<int>(meshes.size()) - 1;
  }

  // A mesh file as loaded, each file read once.
  const RenderMesh& MeshFile(const std::string& path, double scale) {
    const std::string key = path + "@" + std::to_string(scale);
    auto it = file_meshes.find(key);
    if (it == file_meshes.end()) it = file_meshes.emplace(key, LoadRenderMesh(path, scale)).first;
    return it->second;
  }

  // A URDF box, cylinder or sphere visual as a world shape's mesh, kept
  // for the renderer's life (the key names its size).
  const RenderMesh& PrimitiveMesh(const urdf::Geometry& g, std::string* key) {
    worlds::ShapeSpec shape;
    std::ostringstream k;
    k.precision(17);
    if (g.type == urdf::Geometry::BOX) {
      const auto& b = static_cast<const urdf::Box&>(g);
      shape.kind = worlds::ShapeSpec::Kind::kBox;
      shape.box_size_m = Eigen::Vector3d(b.dim.x, b.dim.y, b.dim.z);
      k << "box " << b.dim.x << ' ' << b.dim.y << ' ' << b.dim.z;
    } else if (g.type == urdf::Geometry::CYLINDER) {
      const auto& c = static_cast<const urdf::Cylinder&>(g);
      shape.kind = worlds::ShapeSpec::Kind::kCylinder;
      shape.radius_m = c.radius;
      shape.length_m = c.length;
      k << "cylinder " << c.radius << ' ' << c.length;
    } else {
      shape.kind = worlds::ShapeSpec::Kind::kSphere;
      shape.radius_m = static_cast<const urdf::Sphere&>(g).radius;
      k << "sphere " << shape.radius_m;
    }
    *key = k.str();
    auto it = file_meshes.find(*key);
    if (it == file_meshes.end()) it = file_meshes.emplace(*key, ShapeRenderMesh(shape)).first;
    return it->second;
  }

  // One mesh for all visuals of a URDF link (meshes and box, cylinder and
  // sphere primitives), each placed at its origin and coloured by its
  // material: one drawable per link instead of one per visual (each
  // drawable costs a draw in both passes; the UR5e's links have a body and
  // an accent). Links with the same visuals share the mesh. -1 when the
  // link has no visual.
  int LinkMesh(const robots::Urdf& urdf, const urdf::Link& link) {
    std::ostringstream key;
    key.precision(17);
    std::vector<std::tuple<const RenderMesh*, Eigen::Isometry3d, Eigen::Vector4f>> parts;
    for (const auto& visual : link.visual_array) {
      if (!visual || !visual->geometry) continue;
      const RenderMesh* part = nullptr;
      std::string part_key;
      if (visual->geometry->type == urdf::Geometry::MESH) {
        const auto& mesh = static_cast<const urdf::Mesh&>(*visual->geometry);
        const std::string path = robots::ResolveMeshPath(urdf, mesh.filename);
        part = &MeshFile(path, mesh.scale.x);
        part_key = path + "@" + std::to_string(mesh.scale.x);
      } else {
        part = &PrimitiveMesh(*visual->geometry, &part_key);
      }
      const urdf::Pose& o = visual->origin;
      const Eigen::Isometry3d pose =
          Eigen::Translation3d(o.position.x, o.position.y, o.position.z) *
          Eigen::Quaterniond(o.rotation.w, o.rotation.x, o.rotation.y, o.rotation.z);
      Eigen::Vector4f color(0.7f, 0.7f, 0.7f, 1.0f);
      if (visual->material) {
        const auto& c = visual->material->color;
        color = Eigen::Vector4f(c.r, c.g, c.b, c.a);
      }
      SAIL_THROW_UNLESS(color.allFinite() && color.minCoeff() >= 0.0f && color.maxCoeff() <= 1.0f,
                        "URDF '" << urdf.path << "' link '" << link.name << "' visual '" << part_key
                                 << "': material colour " << color.transpose()
                                 << " is outside [0, 1]");
      parts.emplace_back(part, pose, color);
      key << part_key << ' ' << pose.matrix().reshaped().transpose() << ' ' << color.transpose()
          << ';';
    }
    if (parts.empty()) return -1;
    auto it = mesh_by_key.find(key.str());
    if (it != mesh_by_key.end()) return it->second;
    RenderMesh merged;
    for (const auto& [part, pose, color] : parts) AppendPart(&merged, *part, pose, color);
    const int id = AddMesh(merged);
    mesh_by_key[key.str()] = id;
    return id;
  }

  int TextureFor(const std::string& name) const {
    if (name == "wood") return 0;
    if (name == "checker") return 1;
    return -1;
  }

  // One vertex and index buffer for the whole scene: each drawable gets its
  // own copy of its mesh (all levels), tagged with its index.
  void UploadScene() {
    std::vector<SceneVertex> vertices;
    std::vector<uint32_t> indices;
    for (size_t i = 0; i < drawables.size(); ++i) {
      Drawable& d = drawables[i];
      const IndexedMesh& mesh = meshes[static_cast<size_t>(d.mesh)];
      const auto base_vertex = static_cast<uint32_t>(vertices.size());
      d.base_vertex = base_vertex;
      for (const RenderVertex& v : mesh.vertices) vertices.push_back(ToSceneVertex(v, i));
      d.base_index = static_cast<uint32_t>(indices.size());
      for (uint32_t k : mesh.indices) indices.push_back(base_vertex + k);
      triangles += mesh.triangles();
    }
    glGenVertexArrays(1, &vao);
    glGenBuffers(1, &vbo);
    glGenBuffers(1, &ibo);
    glBindVertexArray(vao);
    glBindBuffer(GL_ARRAY_BUFFER, vbo);
    glBufferData(GL_ARRAY_BUFFER, static_cast<GLsizeiptr>(vertices.size() * sizeof(SceneVertex)),
                 vertices.data(),
                 cloth_drawables.empty() && soft_drawables.empty() && mark_drawables.empty()
                     ? GL_STATIC_DRAW
                     : GL_DYNAMIC_DRAW);
    glBindBuffer(GL_ELEMENT_ARRAY_BUFFER, ibo);
    glBufferData(GL_ELEMENT_ARRAY_BUFFER,
                 static_cast<GLsizeiptr>(indices.size() * sizeof(uint32_t)), indices.data(),
                 GL_STATIC_DRAW);
    const auto at = [](size_t offset) { return reinterpret_cast<void*>(offset); };
    glVertexAttribPointer(0, 3, GL_FLOAT, GL_FALSE, sizeof(SceneVertex),
                          at(offsetof(SceneVertex, position)));
    glVertexAttribPointer(1, 3, GL_FLOAT, GL_FALSE, sizeof(SceneVertex),
                          at(offsetof(SceneVertex, normal)));
    glVertexAttribPointer(2, 2, GL_FLOAT, GL_FALSE, sizeof(SceneVertex),
                          at(offsetof(SceneVertex, uv)));
    glVertexAttribIPointer(3, 1, GL_UNSIGNED_INT, sizeof(SceneVertex),
                           at(offsetof(SceneVertex, drawable)));
    glVertexAttribPointer(4, 4, GL_UNSIGNED_BYTE, GL_TRUE, sizeof(SceneVertex),
                          at(offsetof(SceneVertex, color)));
    for (GLuint a = 0; a < 5; ++a) glEnableVertexAttribArray(a);
    glBindVertexArray(0);
  }

  Target& TargetFor(int w, int h) {
    auto it = targets.find({w, h});
    if (it != targets.end()) return it->second;
    Target t;
    glGenFramebuffers(1, &t.fbo);
    glBindFramebuffer(GL_FRAMEBUFFER, t.fbo);
    auto attach = [&](GLuint* rb, GLenum format, GLenum attachment) {
      glGenRenderbuffers(1, rb);
      glBindRenderbuffer(GL_RENDERBUFFER, *rb);
      glRenderbufferStorage(GL_RENDERBUFFER, format, w, h);
      glFramebufferRenderbuffer(GL_FRAMEBUFFER, attachment, GL_RENDERBUFFER, *rb);
    };
    attach(&t.color, GL_RGBA8, GL_COLOR_ATTACHMENT0);
    attach(&t.segment, GL_R16UI, GL_COLOR_ATTACHMENT1);
    attach(&t.depth, GL_DEPTH_COMPONENT24, GL_DEPTH_ATTACHMENT);  // draw buffers: per frame
    SAIL_THROW_UNLESS(glCheckFramebufferStatus(GL_FRAMEBUFFER) == GL_FRAMEBUFFER_COMPLETE,
                      "renderer: framebuffer " << w << "x" << h << " is incomplete");
    return targets.emplace(std::make_pair(w, h), t).first->second;
  }

  Eigen::Isometry3d PoseOf(const SimWorld& world, const Drawable& d) const {
    switch (d.source) {
      case Source::kRobotLink:
        return world.robot(d.index).LinkPose(d.link) * d.local;
      case Source::kObject:
        return world.object_state(d.index).pose;
      case Source::kArticulationLink:
        return world.ArticulationLinkPose(d.index, d.link) * d.local;
      default:
        return d.local;
    }
  }

  IndexedMesh& MeshOf(size_t k) { return meshes[static_cast<size_t>(drawables[k].mesh)]; }

  // Uploads drawable k's mesh vertices (rewritten on the CPU) into its
  // range of the scene's vertex buffer.
  void UploadVertices(size_t k) {
    const Drawable& d = drawables[k];
    const IndexedMesh& mesh = MeshOf(k);
    std::vector<SceneVertex> vertices(mesh.vertices.size());
    for (size_t v = 0; v < vertices.size(); ++v) vertices[v] = ToSceneVertex(mesh.vertices[v], k);
    glBindBuffer(GL_ARRAY_BUFFER, vbo);
    glBufferSubData(GL_ARRAY_BUFFER, static_cast<GLintptr>(d.base_vertex * sizeof(SceneVertex)),
                    static_cast<GLsizeiptr>(vertices.size() * sizeof(SceneVertex)),
                    vertices.data());
  }

  // Rewrites each cloth's vertices (the back copy's normals flipped); true
  // when any node moved since the last frame.
  bool UpdateCloths(const SimWorld& world) {
    bool moved = false;
    for (size_t k = 0; k < cloth_drawables.size(); ++k) {
      const ClothState c = world.cloth_state(drawables[cloth_drawables[k]].index);
      if (k < cloth_positions.size() && cloth_positions[k] == c.positions_m) continue;
      moved = true;
      if (cloth_positions.size() <= k) cloth_positions.resize(k + 1);
      cloth_positions[k] = c.positions_m;
      WriteNodeVertices(c.positions_m, ClothTriangles(c.nodes_x, c.nodes_y), /*two_sided=*/true,
                        &MeshOf(cloth_drawables[k]));
      UploadVertices(cloth_drawables[k]);
    }
    return moved;
  }

  // Rewrites each soft object's vertices; true when any node moved since
  // the last frame.
  bool UpdateSoftObjects(const SimWorld& world) {
    bool moved = false;
    for (size_t k = 0; k < soft_drawables.size(); ++k) {
      const int object = drawables[soft_drawables[k]].index;
      const auto nodes = world.soft_node_positions(object);
      if (k < soft_positions.size() && soft_positions[k] == nodes) continue;
      moved = true;
      if (soft_positions.size() <= k) soft_positions.resize(k + 1);
      soft_positions[k] = nodes;
      WriteNodeVertices(nodes, world.soft_faces(object), /*two_sided=*/false,
                        &MeshOf(soft_drawables[k]));
      UploadVertices(soft_drawables[k]);
    }
    return moved;
  }

  // Rewrites each strip of marks whose place or cells changed since it was
  // last drawn, its marked cells 0.5 mm above the board.
  void UpdateMarks(const SimWorld& world) {
    constexpr double kAbove_m = 0.0005;
    for (size_t k = 0; k < mark_drawables.size(); ++k) {
      const MarkState& m = world.mark_state(drawables[mark_drawables[k]].index);
      if (k < marks_drawn.size() && marks_drawn[k].marked == m.marked &&
          marks_drawn[k].start_m == m.start_m && marks_drawn[k].end_m == m.end_m)
        continue;
      if (marks_drawn.size() <= k) marks_drawn.resize(k + 1);
      marks_drawn[k] = m;
      WriteMarkVertices(m, kAbove_m, &MeshOf(mark_drawables[k]));
      UploadVertices(mark_drawables[k]);
    }
  }

  // Every drawable's Scene entry at the world's current state.
  void UpdateData(const SimWorld& world) {
    data.resize(drawables.size());
    for (size_t i = 0; i < drawables.size(); ++i) {
      const Drawable& d = drawables[i];
      DrawableData& e = data[i];
      const bool in_world = d.source == Source::kCloth || d.source == Source::kMarks ||
                            d.source == Source::kSoftObject;
      e.model = ToGl(in_world ? Eigen::Isometry3d::Identity() : PoseOf(world, d));
      e.color = d.source == Source::kObject || d.source == Source::kSoftObject
                    ? world.object_state(d.index).color_rgba.cast<float>()
                    : d.color;
      e.info = {d.segment, d.texture, 0, 0};
    }
  }

  // The Scene block for drawables [first, last): std140 puts the three
  // arrays one after the other, each of max_drawables entries.
  void UploadBlock(size_t first, size_t last) {
    const size_t n = static_cast<size_t>(max_drawables);
    block.resize(n * kBlockBytesPerDrawable);
    uint8_t* models = block.data();
    uint8_t* colors = models + n * sizeof(Matrix4f);
    uint8_t* infos = colors + n * sizeof(Eigen::Vector4f);
    for (size_t i = first; i < last; ++i) {
      const size_t k = i - first;
      std::memcpy(models + k * sizeof(Matrix4f), data[i].model.data(), sizeof(Matrix4f));
      std::memcpy(colors + k * sizeof(Eigen::Vector4f), data[i].color.data(),
                  sizeof(Eigen::Vector4f));
      std::memcpy(infos + k * sizeof(data[i].info), data[i].info.data(), sizeof(data[i].info));
    }
    glBindBuffer(GL_UNIFORM_BUFFER, ubo);
    glBufferSubData(GL_UNIFORM_BUFFER, 0, static_cast<GLsizeiptr>(block.size()), block.data());
  }

  // The level of detail of drawable `i` in a pass, or -1 when it is not
  // drawn (outside the camera's frustum; the floor in the shadow pass).
  int LevelFor(size_t i, const PassView& view) const {
    const IndexedMesh& mesh = meshes[static_cast<size_t>(drawables[i].mesh)];
    const double max_px = options.lod_max_error_px;
    if (!view.perspective) {
      if (!drawables[i].casts_shadow) return -1;
      return static_cast<int>(ChooseLevel(mesh, max_px > 0 ? max_px / view.texels_per_m : 0.0));
    }
    const Eigen::Matrix4d model = data[i].model.cast<double>();
    const Eigen::Vector3d c =
        view.world_to_camera *
        (model.topLeftCorner<3, 3>() * mesh.centre.cast<double>() + model.topRightCorner<3, 1>());
    const double r = mesh.radius_m;
    if (options.frustum_culling) {
      bool outside = c.z() + r < view.near_m || c.z() - r > view.far_m;
      for (const Eigen::Vector3d& n : view.side_normals) outside = outside || n.dot(c) < -r;
      if (outside) return -1;
    }
    if (max_px <= 0) return 0;
    // Nearest depth of the bounding sphere: an error of error_m at depth z
    // spans at most about error_m * focal / z pixels (the depth, not the
    // distance, which would understate it off the optical axis).
    const double depth_m = std::max(view.near_m, c.z() - r);
    return static_cast<int>(ChooseLevel(mesh, max_px * depth_m / view.focal_px));
  }

  // Draws the scene with `prog` in as few calls as the Scene block allows,
  // one per run of drawables alike in texturing when `prog` textures;
  // returns the triangles submitted.
  size_t DrawScene(GLuint prog, const PassView& view) {
    const GLint u_first = glGetUniformLocation(prog, "u_first");
    const GLint u_textured = glGetUniformLocation(prog, "u_textured");
    size_t submitted = 0;
    glBindVertexArray(vao);
    glBindBufferBase(GL_UNIFORM_BUFFER, 0, ubo);
    const auto chunk = static_cast<size_t>(max_drawables);
    for (size_t first = 0; first < drawables.size(); first += chunk) {
      const size_t last = std::min(drawables.size(), first + chunk);
      // One chunk (the usual case): uploaded once per frame, by Render.
      if (drawables.size() > chunk) UploadBlock(first, last);
      glUniform1i(u_first, static_cast<GLint>(first));
      for (size_t begin = first; begin < last;) {
        const bool textured = u_textured >= 0 && drawables[begin].texture >= 0;
        size_t end = begin + 1;
        while (end < last && (u_textured < 0 || (drawables[end].texture >= 0) == textured)) ++end;
        counts.clear();
        offsets.clear();
        for (size_t i = begin; i < end; ++i) {
          const int level = LevelFor(i, view);
          if (level < 0) {
            if (view.perspective) ++stats.drawables_culled;
            continue;
          }
          const MeshLevel& l =
              meshes[static_cast<size_t>(drawables[i].mesh)].levels[static_cast<size_t>(level)];
          counts.push_back(static_cast<GLsizei>(l.index_count));
          offsets.push_back(reinterpret_cast<const void*>(
              static_cast<size_t>(drawables[i].base_index + l.first_index) * sizeof(uint32_t)));
          submitted += l.index_count / 3;
        }
        if (!counts.empty()) {
          if (u_textured >= 0) glUniform1i(u_textured, textured ? 1 : 0);
          glMultiDrawElements(GL_TRIANGLES, counts.data(), GL_UNSIGNED_INT, offsets.data(),
                              static_cast<GLsizei>(counts.size()));
        }
        begin = end;
      }
    }
    glBindVertexArray(0);
    return submitted;
  }

  // ------------------------------------------------------------ building

  // The shaders, for as many drawables per call as the driver's largest
  // uniform block holds, and the texture array.
  void CompilePrograms() {
    // As many drawables per call as the driver's largest uniform block holds
    // (llvmpipe: 64 KiB), at most 256.
    GLint block_bytes = 0;
    glGetIntegerv(GL_MAX_UNIFORM_BLOCK_SIZE, &block_bytes);
    max_drawables = std::clamp(block_bytes / static_cast<int>(kBlockBytesPerDrawable), 1, 256);
    if (options.max_drawables_per_call > 0)
      max_drawables = std::min(max_drawables, options.max_drawables_per_call);
    program = Link(kVertexShader, kFragmentShader, max_drawables);
    shadow_program = Link(kShadowVertexShader, kShadowFragmentShader, max_drawables);
    textures = UploadTextureArray({WoodTexture(256), CheckerTexture(256)}, 256);
  }

  // One drawable per visible link of a URDF (a robot's or an
  // articulation's, `index` of its kind), segment ids first_segment + the
  // link's position in name order (from 1).
  void AddLinkDrawables(const robots::Urdf& urdf, Source source, int index, int first_segment) {
    int link_index = 0;
    for (const auto& [name, link] : urdf.model->links_) {
      ++link_index;
      Drawable d;
      d.mesh = LinkMesh(urdf, *link);
      if (d.mesh < 0) continue;
      d.color = Eigen::Vector4f::Ones();  // the materials are in the vertices
      d.source = source;
      d.index = index;
      d.link = name;
      d.segment = static_cast<uint16_t>(first_segment + link_index);
      drawables.push_back(d);
    }
  }

  // One drawable per robot link, articulation link, object, scenery body and the floor.
  void BuildDrawables(const SimWorld& world) {
    const worlds::WorldSpec& spec = world.spec();
    // Robot links, objects, scenery, floor: nearer and smaller things first,
    // so that the depth test rejects the pixels of what lies behind them
    // before they are shaded.
    for (int r = 0; r < world.num_robots(); ++r)
      AddLinkDrawables(world.robot(r).urdf(), Source::kRobotLink, r, 1000 * (r + 1));
    for (int a = 0; a < world.num_articulations(); ++a)
      AddLinkDrawables(world.articulation_urdf(a), Source::kArticulationLink, a,
                       500 + worlds::kMaxArticulationLinks * a);
    file_meshes.clear();  // merged into the links' meshes
    for (int c = 0; c < world.num_cloths(); ++c) {
      const worlds::ClothSpec& spec_c = spec.cloths[static_cast<size_t>(c)];
      Drawable d;
      meshes.push_back(ClothMesh(spec_c.nodes[0], spec_c.nodes[1], spec_c.color_rgba));
      d.mesh = static_cast<int>(meshes.size()) - 1;
      d.color = Eigen::Vector4f::Ones();  // the cloth's colour is in its vertices
      d.source = Source::kCloth;
      d.index = c;
      d.segment = static_cast<uint16_t>(kFirstClothSegment + c);
      cloth_drawables.push_back(drawables.size());
      drawables.push_back(d);
    }
    // Marks before the boards they lie on.
    for (int m = 0; m < world.num_marks(); ++m) {
      Drawable d;
      meshes.push_back(MarksMesh(world.mark_state(m)));
      d.mesh = static_cast<int>(meshes.size()) - 1;
      d.color = Eigen::Vector4f::Ones();  // the marks' colour is in their vertices
      d.source = Source::kMarks;
      d.index = m;
      d.segment = static_cast<uint16_t>(kFirstMarkSegment + m);
      d.casts_shadow = false;  // flat on the board
      mark_drawables.push_back(drawables.size());
      drawables.push_back(d);
    }
    for (int i = 0; i < world.num_objects(); ++i) {
      Drawable d;
      if (world.object_is_soft(i)) {
        meshes.push_back(SoftObjectMesh(static_cast<int>(world.soft_node_positions(i).rows()),
                                        world.soft_faces(i)));
        d.mesh = static_cast<int>(meshes.size()) - 1;
        d.source = Source::kSoftObject;
        d.index = i;
        d.segment = static_cast<uint16_t>(100 + i);
        soft_drawables.push_back(drawables.size());
        drawables.push_back(d);
        continue;
      }
      d.mesh = AddMesh(ShapeRenderMesh(spec.objects[static_cast<size_t>(i)].shape));
      d.source = Source::kObject;
      d.index = i;
      d.segment = static_cast<uint16_t>(100 + i);
      d.texture = TextureFor(spec.objects[static_cast<size_t>(i)].texture);
      drawables.push_back(d);
    }
    for (size_t i = 0; i < spec.scenery.size(); ++i) {
      const auto& s = spec.scenery[i];
      Drawable d;
      d.mesh = AddMesh(ShapeRenderMesh(s.shape));
      d.color = s.color_rgba.cast<float>();
      d.texture = TextureFor(s.texture);
      d.segment = static_cast<uint16_t>(1 + i);
      d.local = s.pose;
      drawables.push_back(d);
    }
    worlds::ShapeSpec floor;
    floor.box_size_m = Eigen::Vector3d(8.0, 8.0, 0.01);
    Drawable f;
    f.mesh = AddMesh(ShapeRenderMesh(floor));
    f.color = Eigen::Vector4f(0.42f, 0.43f, 0.45f, 1.0f);
    f.local = Eigen::Isometry3d(Eigen::Translation3d(0, 0, spec.floor_z_m - 0.005));
    f.casts_shadow = false;
    drawables.push_back(f);
  }

  // The uniform buffer that carries every drawable's block.
  void CreateDrawableBuffer() {
    glGenBuffers(1, &ubo);
    glBindBuffer(GL_UNIFORM_BUFFER, ubo);
    glBufferData(
        GL_UNIFORM_BUFFER,
        static_cast<GLsizeiptr>(static_cast<size_t>(max_drawables) * kBlockBytesPerDrawable),
        nullptr, GL_DYNAMIC_DRAW);
  }

  // The light's shadow map, sized for the largest camera.
  void BuildShadowMap(const SimWorld& world) {
    const worlds::WorldSpec& spec = world.spec();
    // The light's shadow box centres on the objects and robots.
    Eigen::Vector3d sum = Eigen::Vector3d::Zero();
    for (int i = 0; i < world.num_objects(); ++i) sum += world.object_state(i).pose.translation();
    for (const auto& r : spec.robots) sum += r.base_pose.translation();
    scene_centre =
        sum / std::max<size_t>(1, static_cast<size_t>(world.num_objects()) + spec.robots.size());

    // Shadow map.
    int largest = 0;
    for (const auto& c : cameras) largest = std::max({largest, c.width_px, c.height_px});
    shadow_size = std::clamp(largest, 128, 1024);
    glGenTextures(1, &shadow_map);
    glBindTexture(GL_TEXTURE_2D, shadow_map);
    glTexImage2D(GL_TEXTURE_2D, 0, GL_DEPTH_COMPONENT24, shadow_size, shadow_size, 0,
                 GL_DEPTH_COMPONENT, GL_FLOAT, nullptr);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, GL_LINEAR);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, GL_LINEAR);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_COMPARE_MODE, GL_COMPARE_REF_TO_TEXTURE);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_COMPARE_FUNC, GL_LEQUAL);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_S, GL_CLAMP_TO_EDGE);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_T, GL_CLAMP_TO_EDGE);
    glGenFramebuffers(1, &shadow_fbo);
    glBindFramebuffer(GL_FRAMEBUFFER, shadow_fbo);
    glFramebufferTexture2D(GL_FRAMEBUFFER, GL_DEPTH_ATTACHMENT, GL_TEXTURE_2D, shadow_map, 0);
    glDrawBuffer(GL_NONE);
    glReadBuffer(GL_NONE);
    SAIL_THROW_UNLESS(glCheckFramebufferStatus(GL_FRAMEBUFFER) == GL_FRAMEBUFFER_COMPLETE,
                      "renderer: shadow framebuffer is incomplete");
  }

  // ------------------------------------------------------------ passes

  // The shadow map from the light (light: its view-projection).
  void ShadowPass(const Matrix4f& light, bool nodes_moved) {
    // Shadow pass from the light, only when something moved since the last
    // one: every camera of the same tick shares it.
    const bool moved = nodes_moved || shadow_data.size() != data.size() ||
                       !std::equal(data.begin(), data.end(), shadow_data.begin(),
                                   [](const DrawableData& a, const DrawableData& b) {
                                     return a.model == b.model;
                                   });
    if (moved) {
      glBindFramebuffer(GL_FRAMEBUFFER, shadow_fbo);
      glViewport(0, 0, shadow_size, shadow_size);
      glClear(GL_DEPTH_BUFFER_BIT);
      glEnable(GL_POLYGON_OFFSET_FILL);
      glPolygonOffset(2.0f, 4.0f);
      glUseProgram(shadow_program);
      glUniformMatrix4fv(glGetUniformLocation(shadow_program, "u_light_view_proj"), 1, GL_FALSE,
                         light.data());
      PassView shadow_view;
      shadow_view.perspective = false;
      shadow_view.texels_per_m = shadow_size / (2.0 * shadow_half_m);
      stats.shadow_triangles = DrawScene(shadow_program, shadow_view);
      glDisable(GL_POLYGON_OFFSET_FILL);
      shadow_data = data;
    }
    stats.shadow_reused = !moved;
  }

  // The camera's view into its target: colour, and segment ids when asked.
  void CameraPass(const CameraModel& cam, const Matrix4f& light, RenderOutputs outputs) {
    Target& t = TargetFor(cam.width_px, cam.height_px);
    glBindFramebuffer(GL_FRAMEBUFFER, t.fbo);
    glViewport(0, 0, cam.width_px, cam.height_px);
    const GLfloat sky[] = {0.80f, 0.84f, 0.90f, 1.0f};
    const GLuint none[] = {0, 0, 0, 0};
    // Segment ids are written only when asked for: one target less to store.
    const GLenum buffers[] = {GL_COLOR_ATTACHMENT0, GL_COLOR_ATTACHMENT1};
    glDrawBuffers(outputs.segmentation ? 2 : 1, buffers);
    glClearBufferfv(GL_COLOR, 0, sky);
    if (outputs.segmentation) glClearBufferuiv(GL_COLOR, 1, none);
    glClear(GL_DEPTH_BUFFER_BIT);
    glUseProgram(program);
    const Matrix4f view_proj = Projection(cam) * View(cam);
    glUniformMatrix4fv(glGetUniformLocation(program, "u_view_proj"), 1, GL_FALSE, view_proj.data());
    glUniformMatrix4fv(glGetUniformLocation(program, "u_light_view_proj"), 1, GL_FALSE,
                       light.data());
    const Eigen::Vector3f light_direction = light_dir.normalized().cast<float>();
    glUniform3fv(glGetUniformLocation(program, "u_light_dir"), 1, light_direction.data());
    // A viewer at infinity along the optical axis (OpenGL's fixed-function
    // default): one half vector per frame instead of two normalisations per
    // pixel, an eighth of a small frame's cost in software.
    const Eigen::Vector3f half =
        (-light_direction - cam.pose.rotation().col(2).cast<float>()).normalized();
    glUniform3fv(glGetUniformLocation(program, "u_half"), 1, half.data());
    glUniform1i(glGetUniformLocation(program, "u_textures"), 0);
    glUniform1i(glGetUniformLocation(program, "u_shadow"), 1);
    glActiveTexture(GL_TEXTURE0);
    glBindTexture(GL_TEXTURE_2D_ARRAY, textures);
    glActiveTexture(GL_TEXTURE1);
    glBindTexture(GL_TEXTURE_2D, shadow_map);
    stats.camera_triangles = DrawScene(program, CameraPassView(cam));
  }

  // The camera's target into `out`, stamped `stamp_s`.
  void ReadBack(const CameraModel& cam, double stamp_s, RenderOutputs outputs, CameraImage* out) {
    // Read back what was asked for; rows flipped so that the top row is first.
    const int w = cam.width_px, h = cam.height_px;
    const size_t n = static_cast<size_t>(w) * static_cast<size_t>(h), row = static_cast<size_t>(w);
    glPixelStorei(GL_PACK_ALIGNMENT, 1);
    glReadBuffer(GL_COLOR_ATTACHMENT0);
    rgba.resize(n * 4);  // RGBA: Mesa's RGB read-back converts slowly
    glReadPixels(0, 0, w, h, GL_RGBA, GL_UNSIGNED_BYTE, rgba.data());
    if (outputs.segmentation) {
      segment.resize(n);
      glReadBuffer(GL_COLOR_ATTACHMENT1);
      glReadPixels(0, 0, w, h, GL_RED_INTEGER, GL_UNSIGNED_SHORT, segment.data());
    }
    if (outputs.depth) {
      depth.resize(n);
      glReadPixels(0, 0, w, h, GL_DEPTH_COMPONENT, GL_FLOAT, depth.data());
    }
    SAIL_THROW_UNLESS(glGetError() == GL_NO_ERROR,
                      "renderer: OpenGL error while rendering camera " << cam.name);
    out->width_px = w;
    out->height_px = h;
    out->stamp_s = stamp_s;
    out->rgb.resize(n * 3);
    for (int y = 0; y < h; ++y) {
      const uint8_t* src = &rgba[static_cast<size_t>(h - 1 - y) * row * 4];
      uint8_t* dst = &out->rgb[static_cast<size_t>(y) * row * 3];
      for (size_t x = 0; x < row; ++x, src += 4, dst += 3) {
        dst[0] = src[0];
        dst[1] = src[1];
        dst[2] = src[2];
      }
    }
    out->segmentation.resize(outputs.segmentation ? n : 0);
    if (outputs.segmentation)
      for (int y = 0; y < h; ++y)
        std::memcpy(&out->segmentation[static_cast<size_t>(y) * row],
                    &segment[static_cast<size_t>(h - 1 - y) * row], row * sizeof(uint16_t));
    out->depth_m.resize(outputs.depth ? n : 0);
    if (outputs.depth) {
      // Window depth d in [0, 1] -> metres along the optical axis:
      // z = n f / (f - d (f - n)) for a perspective projection.
      const double near = cam.near_m, far = cam.far_m;
      for (int y = 0; y < h; ++y) {
        const float* src = &depth[static_cast<size_t>(h - 1 - y) * row];
        float* dst = &out->depth_m[static_cast<size_t>(y) * row];
        for (size_t x = 0; x < row; ++x)
          dst[x] = src[x] >= 1.0f ? static_cast<float>(far)
                                  : static_cast<float>(near * far / (far - src[x] * (far - near)));
      }
    }
  }
};

Renderer::Renderer(const SimWorld& world, RendererOptions options)
    : impl_((renderers_built.fetch_add(1), std::make_unique<Impl>())) {
  Impl& m = *impl_;
  SAIL_THROW_UNLESS(options.lod_max_error_px >= 0.0,
                    "renderer: lod_max_error_px must be >= 0, got " << options.lod_max_error_px);
  SAIL_THROW_UNLESS(
      options.max_drawables_per_call >= 0,
      "renderer: max_drawables_per_call must be >= 0, got " << options.max_drawables_per_call);
  m.options = options;
  m.cameras = world.spec().cameras;
  m.CompilePrograms();
  m.BuildDrawables(world);
  m.UploadScene();
  m.CreateDrawableBuffer();
  m.BuildShadowMap(world);
  glEnable(GL_DEPTH_TEST);
  // Back faces are never seen on closed meshes (open ones, such as cups, model
  // their inner walls): culling them halves the triangles set up per pass,
  // which is most of a small frame's cost in software.
  glEnable(GL_CULL_FACE);
  glCullFace(GL_BACK);
  SAIL_THROW_UNLESS(glGetError() == GL_NO_ERROR, "renderer: OpenGL error while building the scene");
}

Renderer::~Renderer() = default;

int Renderer::num_cameras() const { return static_cast<int>(impl_->cameras.size()); }

int Renderer::CameraIndex(const std::string& name) const {
  std::string known;
  for (size_t i = 0; i < impl_->cameras.size(); ++i) {
    if (impl_->cameras[i].name == name) return static_cast<int>(i);
    known += " " + impl_->cameras[i].name;
  }
  SAIL_THROW("no camera '" << name << "'; cameras:" << (known.empty() ? " none" : known));
}

CameraModel Renderer::Camera(const SimWorld& world, int camera) const {
  SAIL_THROW_UNLESS(camera >= 0 && camera < num_cameras(), "no camera " << camera);
  const worlds::CameraSpec& c = impl_->cameras[static_cast<size_t>(camera)];
  CameraModel m;
  m.name = c.name;
  m.width_px = c.width_px;
  m.height_px = c.height_px;
  m.fy = 0.5 * c.height_px / std::tan(0.5 * c.vertical_fov_rad);
  m.fx = m.fy;
  m.cx = 0.5 * c.width_px;
  m.cy = 0.5 * c.height_px;
  m.near_m = c.near_m;
  m.far_m = c.far_m;
  m.pose = c.pose;
  if (!c.attach_robot.empty())
    m.pose = world.robot(world.RobotIndex(c.attach_robot)).LinkPose(c.attach_link) * c.pose;
  return m;
}

void Renderer::Render(const SimWorld& world, int camera, CameraImage* out, RenderOutputs outputs) {
  Impl& m = *impl_;
  m.egl.MakeCurrent();
  const CameraModel cam = Camera(world, camera);
  const Matrix4f light = LightViewProjection(m.light_dir, m.scene_centre, m.shadow_half_m);
  m.stats = RenderStats{};
  // Every drawable's pose, colour and ids, uploaded once for both passes.
  m.UpdateData(world);
  if (m.drawables.size() <= static_cast<size_t>(m.max_drawables))
    m.UploadBlock(0, m.drawables.size());
  const bool cloth_moved = m.UpdateCloths(world);
  const bool soft_moved = m.UpdateSoftObjects(world);
  m.UpdateMarks(world);
  m.ShadowPass(light, cloth_moved || soft_moved);
  m.CameraPass(cam, light, outputs);
  m.ReadBack(cam, world.time_s(), outputs, out);
}

const RenderStats& Renderer::last_stats() const { return impl_->stats; }

int SuggestedSoftwareRenderThreads(const std::vector<worlds::CameraSpec>& cameras) {
  if (std::getenv("LP_NUM_THREADS") != nullptr) return -1;  // the user's choice stands
  for (const auto& c : cameras)
    if (static_cast<long long>(c.width_px) * c.height_px > kSmallFramePixels) return -1;
  return 0;
}

int ParseSoftwareRenderThreads(const std::string& text,
                               const std::vector<worlds::CameraSpec>& cameras,
                               const std::string& what) {
  if (text == "auto") return SuggestedSoftwareRenderThreads(cameras);
  if (text == "mesa") return -1;
  size_t used = 0;
  int n = -1;
  try {
    n = std::stoi(text, &used);
  } catch (const std::exception&) {
    used = 0;
  }
  SAIL_THROW_UNLESS(
      used == text.size() && n >= 0 && n <= 64,
      what << " must be 'auto', 'mesa' or a thread count 0..64, got '" << text << "'");
  return n;
}

void SetSoftwareRenderThreads(int threads) {
  SAIL_THROW_UNLESS(threads >= 0, "software render threads must be >= 0, got " << threads);
  SAIL_THROW_UNLESS(renderers_built.load() == 0,
                    "software render threads must be set before the first renderer is built");
  // Mesa reads it when its software screen is created (at the first EGL
  // initialisation; it is read again after the last renderer has gone, but
  // this setting is for the process and is refused once a renderer exists).
  SAIL_THROW_UNLESS(::setenv("LP_NUM_THREADS", std::to_string(threads).c_str(), 1) == 0,
                    "cannot set LP_NUM_THREADS");
}

size_t Renderer::triangles_per_frame() const { return impl_->triangles; }
const std::string& Renderer::gl_description() const { return impl_->egl.description(); }

}  // namespace sail::server
