#include "sail/server/renderer.h"

#define GL_GLEXT_PROTOTYPES
#include <GL/glcorearb.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstring>
#include <map>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>
#include <unordered_map>

#include "render_mesh.h"
#include "sail/common/check.h"
#include "sail/server/egl_context.h"

namespace sail::server {
namespace {

using Eigen::Matrix4f;

// ------------------------------------------------------------ shaders

const char* kVertexShader = R"(#version 330 core
layout(location = 0) in vec3 a_pos;
layout(location = 1) in vec3 a_normal;
layout(location = 2) in vec2 a_uv;
uniform mat4 u_model;
uniform mat4 u_view_proj;
uniform mat4 u_light_view_proj;
uniform mat3 u_normal;
out vec3 v_world;
out vec3 v_normal;
out vec2 v_uv;
out vec4 v_light;
void main() {
  vec4 w = u_model * vec4(a_pos, 1.0);
  v_world = w.xyz;
  v_normal = u_normal * a_normal;
  v_uv = a_uv;
  v_light = u_light_view_proj * w;
  gl_Position = u_view_proj * w;
})";

const char* kFragmentShader = R"(#version 330 core
in vec3 v_world;
in vec3 v_normal;
in vec2 v_uv;
in vec4 v_light;
uniform vec4 u_color;
uniform int u_textured;
uniform sampler2D u_texture;
uniform sampler2DShadow u_shadow;
uniform vec3 u_light_dir;
uniform vec3 u_eye;
uniform uint u_segment;
layout(location = 0) out vec4 o_color;
layout(location = 1) out uint o_segment;
void main() {
  vec3 n = normalize(v_normal);
  vec3 base = u_color.rgb;
  if (u_textured == 1) base *= texture(u_texture, v_uv * 1.5).rgb;
  vec3 l = -u_light_dir;
  float diffuse = max(dot(n, l), 0.0);
  // Shadow map, one bilinear percentage-closer tap (four texels compared
  // by the sampler): nine taps cost a third of a 640x480 frame in software.
  vec3 p = v_light.xyz / v_light.w * 0.5 + 0.5;
  float bias = max(0.006 * (1.0 - dot(n, l)), 0.0015);  // slope-scaled against acne
  float lit = texture(u_shadow, vec3(p.xy, p.z - bias));
  if (p.z > 1.0 || p.x < 0.0 || p.x > 1.0 || p.y < 0.0 || p.y > 1.0) lit = 1.0;
  vec3 h = normalize(l + normalize(u_eye - v_world));
  float specular = pow(max(dot(n, h), 0.0), 32.0) * 0.2;
  o_color = vec4(base * (0.35 + 0.65 * diffuse * lit) + vec3(specular * lit), 1.0);
  o_segment = u_segment;
})";

const char* kShadowVertexShader = R"(#version 330 core
layout(location = 0) in vec3 a_pos;
uniform mat4 u_model;
uniform mat4 u_light_view_proj;
void main() { gl_Position = u_light_view_proj * u_model * vec4(a_pos, 1.0); })";

const char* kShadowFragmentShader = R"(#version 330 core
void main() {})";

GLuint Compile(GLenum type, const char* source) {
  const GLuint s = glCreateShader(type);
  glShaderSource(s, 1, &source, nullptr);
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

GLuint Link(const char* vs, const char* fs) {
  const GLuint p = glCreateProgram();
  const GLuint v = Compile(GL_VERTEX_SHADER, vs), f = Compile(GL_FRAGMENT_SHADER, fs);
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

GLuint UploadTexture(const std::vector<uint8_t>& rgb, int size) {
  GLuint tex = 0;
  glGenTextures(1, &tex);
  glBindTexture(GL_TEXTURE_2D, tex);
  glTexImage2D(GL_TEXTURE_2D, 0, GL_RGB8, size, size, 0, GL_RGB, GL_UNSIGNED_BYTE, rgb.data());
  glGenerateMipmap(GL_TEXTURE_2D);
  glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, GL_LINEAR_MIPMAP_LINEAR);
  glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, GL_LINEAR);
  glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_S, GL_REPEAT);
  glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_T, GL_REPEAT);
  return tex;
}

struct GpuMesh {
  GLuint vao = 0, vbo = 0, ibo = 0;
  GLsizei indices = 0;
  size_t triangles = 0;
};

// Welds bit-identical vertices of a triangle list into an indexed mesh: the
// software rasteriser shades each shared vertex once instead of once per
// triangle.
void Weld(const RenderMesh& m, std::vector<RenderVertex>* unique, std::vector<uint32_t>* indices) {
  struct Key {
    std::array<uint32_t, 8> bits;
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
    static_assert(sizeof(RenderVertex) == sizeof(k.bits), "RenderVertex is 8 floats");
    std::memcpy(k.bits.data(), &v, sizeof(v));
    const auto [it, added] = index_of.emplace(k, static_cast<uint32_t>(unique->size()));
    if (added) unique->push_back(v);
    indices->push_back(it->second);
  }
}

GpuMesh Upload(const RenderMesh& m) {
  std::vector<RenderVertex> vertices;
  std::vector<uint32_t> indices;
  Weld(m, &vertices, &indices);
  GpuMesh g;
  glGenVertexArrays(1, &g.vao);
  glGenBuffers(1, &g.vbo);
  glGenBuffers(1, &g.ibo);
  glBindVertexArray(g.vao);
  glBindBuffer(GL_ARRAY_BUFFER, g.vbo);
  glBufferData(GL_ARRAY_BUFFER, static_cast<GLsizeiptr>(vertices.size() * sizeof(RenderVertex)),
               vertices.data(), GL_STATIC_DRAW);
  glBindBuffer(GL_ELEMENT_ARRAY_BUFFER, g.ibo);
  glBufferData(GL_ELEMENT_ARRAY_BUFFER, static_cast<GLsizeiptr>(indices.size() * sizeof(uint32_t)),
               indices.data(), GL_STATIC_DRAW);
  glVertexAttribPointer(0, 3, GL_FLOAT, GL_FALSE, sizeof(RenderVertex), reinterpret_cast<void*>(0));
  glVertexAttribPointer(1, 3, GL_FLOAT, GL_FALSE, sizeof(RenderVertex),
                        reinterpret_cast<void*>(3 * sizeof(float)));
  glVertexAttribPointer(2, 2, GL_FLOAT, GL_FALSE, sizeof(RenderVertex),
                        reinterpret_cast<void*>(6 * sizeof(float)));
  glEnableVertexAttribArray(0);
  glEnableVertexAttribArray(1);
  glEnableVertexAttribArray(2);
  glBindVertexArray(0);
  g.indices = static_cast<GLsizei>(indices.size());
  g.triangles = m.triangles();
  return g;
}

// Where a drawable's pose comes from each frame.
enum class Source { kFixed, kRobotLink, kObject };

struct Drawable {
  int mesh = 0;
  Eigen::Vector4f color{0.7f, 0.7f, 0.7f, 1.0f};
  int texture = -1;
  uint16_t segment = 0;
  Source source = Source::kFixed;
  int index = 0;     // robot or object index
  std::string link;  // robot link
  Eigen::Isometry3d local =
      Eigen::Isometry3d::Identity();  // visual origin in the link, or the fixed pose
};

struct Target {
  GLuint fbo = 0, color = 0, segment = 0, depth = 0;
};

}  // namespace

Eigen::Vector3d CameraModel::Project(const Eigen::Vector3d& world_point) const {
  const Eigen::Vector3d p = pose.inverse() * world_point;
  return {fx * p.x() / p.z() + cx, fy * p.y() / p.z() + cy, p.z()};
}

struct Renderer::Impl {
  EglContext egl;
  GLuint program = 0, shadow_program = 0;
  std::vector<GpuMesh> meshes;
  std::map<std::string, int> mesh_by_file;
  std::vector<Drawable> drawables;
  std::vector<GLuint> textures;  // 0 wood, 1 checker
  std::vector<worlds::CameraSpec> cameras;
  std::map<std::pair<int, int>, Target> targets;
  GLuint shadow_fbo = 0, shadow_map = 0;
  // Shadow map side: about the largest camera's, within [128, 1024]; the
  // shadow pass is a large share of a small frame's cost in software.
  int shadow_size = 512;
  Eigen::Vector3d light_dir{-0.35, 0.25, -1.0};
  Eigen::Vector3d scene_centre{0, 0, 0};
  size_t triangles = 0;
  // The shadow map is drawn once per world state (tick, episode seed).
  long long shadow_tick = -1;
  uint64_t shadow_seed = 0;
  bool shadow_valid = false;
  std::vector<uint8_t> rgba;
  std::vector<float> depth;
  std::vector<uint16_t> segment;

  int AddMesh(const RenderMesh& m) {
    meshes.push_back(Upload(m));
    triangles += m.triangles();
    return static_cast<int>(meshes.size()) - 1;
  }

  int MeshFile(const std::string& path, double scale) {
    const std::string key = path + "@" + std::to_string(scale);
    auto it = mesh_by_file.find(key);
    if (it != mesh_by_file.end()) {
      triangles += meshes[static_cast<size_t>(it->second)].triangles;
      return it->second;
    }
    const int id = AddMesh(LoadRenderMesh(path, scale));
    mesh_by_file[key] = id;
    return id;
  }

  int TextureFor(const std::string& name) const {
    if (name == "wood") return 0;
    if (name == "checker") return 1;
    return -1;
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
    attach(&t.depth, GL_DEPTH_COMPONENT24, GL_DEPTH_ATTACHMENT);
    const GLenum buffers[] = {GL_COLOR_ATTACHMENT0, GL_COLOR_ATTACHMENT1};
    glDrawBuffers(2, buffers);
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
      default:
        return d.local;
    }
  }

  void DrawAll(const SimWorld& world, GLuint prog, bool shading) {
    const GLint u_model = glGetUniformLocation(prog, "u_model");
    const GLint u_normal = shading ? glGetUniformLocation(prog, "u_normal") : -1;
    const GLint u_color = shading ? glGetUniformLocation(prog, "u_color") : -1;
    const GLint u_textured = shading ? glGetUniformLocation(prog, "u_textured") : -1;
    const GLint u_segment = shading ? glGetUniformLocation(prog, "u_segment") : -1;
    for (const Drawable& d : drawables) {
      const Eigen::Isometry3d pose = PoseOf(world, d);
      const Matrix4f model = ToGl(pose);
      glUniformMatrix4fv(u_model, 1, GL_FALSE, model.data());
      if (shading) {
        const Eigen::Matrix3f normal = pose.linear().cast<float>();  // rigid: rotation only
        glUniformMatrix3fv(u_normal, 1, GL_FALSE, normal.data());
        Eigen::Vector4f color = d.color;
        if (d.source == Source::kObject)
          color = world.object_state(d.index).color_rgba.cast<float>();
        glUniform4fv(u_color, 1, color.data());
        glUniform1i(u_textured, d.texture >= 0 ? 1 : 0);
        if (d.texture >= 0) {
          glActiveTexture(GL_TEXTURE0);
          glBindTexture(GL_TEXTURE_2D, textures[static_cast<size_t>(d.texture)]);
        }
        glUniform1ui(u_segment, d.segment);
      }
      const GpuMesh& m = meshes[static_cast<size_t>(d.mesh)];
      glBindVertexArray(m.vao);
      glDrawElements(GL_TRIANGLES, m.indices, GL_UNSIGNED_INT, nullptr);
    }
  }
};

Renderer::Renderer(const SimWorld& world) : impl_(std::make_unique<Impl>()) {
  Impl& m = *impl_;
  m.program = Link(kVertexShader, kFragmentShader);
  m.shadow_program = Link(kShadowVertexShader, kShadowFragmentShader);
  m.textures.push_back(UploadTexture(WoodTexture(256), 256));
  m.textures.push_back(UploadTexture(CheckerTexture(256), 256));
  const worlds::WorldSpec& spec = world.spec();
  m.cameras = spec.cameras;

  // Floor, scenery, objects, robot links.
  worlds::ShapeSpec floor;
  floor.box_size_m = Eigen::Vector3d(8.0, 8.0, 0.01);
  Drawable f;
  f.mesh = m.AddMesh(ShapeRenderMesh(floor));
  f.color = Eigen::Vector4f(0.42f, 0.43f, 0.45f, 1.0f);
  f.local = Eigen::Isometry3d(Eigen::Translation3d(0, 0, spec.floor_z_m - 0.005));
  m.drawables.push_back(f);
  for (size_t i = 0; i < spec.scenery.size(); ++i) {
    const auto& s = spec.scenery[i];
    Drawable d;
    d.mesh = m.AddMesh(ShapeRenderMesh(s.shape));
    d.color = s.color_rgba.cast<float>();
    d.texture = m.TextureFor(s.texture);
    d.segment = static_cast<uint16_t>(1 + i);
    d.local = s.pose;
    m.drawables.push_back(d);
  }
  for (int i = 0; i < world.num_objects(); ++i) {
    Drawable d;
    d.mesh = m.AddMesh(ShapeRenderMesh(spec.objects[static_cast<size_t>(i)].shape));
    d.source = Source::kObject;
    d.index = i;
    d.segment = static_cast<uint16_t>(100 + i);
    d.texture = m.TextureFor(spec.objects[static_cast<size_t>(i)].texture);
    m.drawables.push_back(d);
  }
  for (int r = 0; r < world.num_robots(); ++r) {
    const robots::Urdf& urdf = world.robot(r).urdf();
    int link_index = 0;
    for (const auto& [name, link] : urdf.model->links_) {
      ++link_index;
      for (const auto& visual : link->visual_array) {
        if (!visual || !visual->geometry || visual->geometry->type != urdf::Geometry::MESH)
          continue;
        const auto& mesh = static_cast<const urdf::Mesh&>(*visual->geometry);
        Drawable d;
        d.mesh = m.MeshFile(robots::ResolveMeshPath(urdf, mesh.filename), mesh.scale.x);
        const urdf::Pose& o = visual->origin;
        d.local = Eigen::Translation3d(o.position.x, o.position.y, o.position.z) *
                  Eigen::Quaterniond(o.rotation.w, o.rotation.x, o.rotation.y, o.rotation.z);
        if (visual->material) {
          const auto& c = visual->material->color;
          d.color = Eigen::Vector4f(c.r, c.g, c.b, c.a);
        }
        d.source = Source::kRobotLink;
        d.index = r;
        d.link = name;
        d.segment = static_cast<uint16_t>(1000 * (r + 1) + link_index);
        m.drawables.push_back(d);
      }
    }
  }
  // The light's shadow box centres on the objects and robots.
  Eigen::Vector3d sum = Eigen::Vector3d::Zero();
  for (int i = 0; i < world.num_objects(); ++i) sum += world.object_state(i).pose.translation();
  for (const auto& r : spec.robots) sum += r.base_pose.translation();
  m.scene_centre =
      sum / std::max<size_t>(1, static_cast<size_t>(world.num_objects()) + spec.robots.size());

  // Shadow map.
  int largest = 0;
  for (const auto& c : m.cameras) largest = std::max({largest, c.width_px, c.height_px});
  m.shadow_size = std::clamp(largest, 128, 1024);
  glGenTextures(1, &m.shadow_map);
  glBindTexture(GL_TEXTURE_2D, m.shadow_map);
  glTexImage2D(GL_TEXTURE_2D, 0, GL_DEPTH_COMPONENT24, m.shadow_size, m.shadow_size, 0,
               GL_DEPTH_COMPONENT, GL_FLOAT, nullptr);
  glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, GL_LINEAR);
  glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, GL_LINEAR);
  glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_COMPARE_MODE, GL_COMPARE_REF_TO_TEXTURE);
  glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_COMPARE_FUNC, GL_LEQUAL);
  glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_S, GL_CLAMP_TO_EDGE);
  glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_T, GL_CLAMP_TO_EDGE);
  glGenFramebuffers(1, &m.shadow_fbo);
  glBindFramebuffer(GL_FRAMEBUFFER, m.shadow_fbo);
  glFramebufferTexture2D(GL_FRAMEBUFFER, GL_DEPTH_ATTACHMENT, GL_TEXTURE_2D, m.shadow_map, 0);
  glDrawBuffer(GL_NONE);
  glReadBuffer(GL_NONE);
  SAIL_THROW_UNLESS(glCheckFramebufferStatus(GL_FRAMEBUFFER) == GL_FRAMEBUFFER_COMPLETE,
                    "renderer: shadow framebuffer is incomplete");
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

void Renderer::Render(const SimWorld& world, int camera, CameraImage* out) {
  Impl& m = *impl_;
  m.egl.MakeCurrent();
  const CameraModel cam = Camera(world, camera);
  const Matrix4f light = LightViewProjection(m.light_dir, m.scene_centre, 2.0);

  // Shadow pass from the light, once per world state: every camera of the
  // same tick shares it.
  if (!m.shadow_valid || m.shadow_tick != world.tick() || m.shadow_seed != world.status().seed) {
    glBindFramebuffer(GL_FRAMEBUFFER, m.shadow_fbo);
    glViewport(0, 0, m.shadow_size, m.shadow_size);
    glClear(GL_DEPTH_BUFFER_BIT);
    glEnable(GL_POLYGON_OFFSET_FILL);
    glPolygonOffset(2.0f, 4.0f);
    glUseProgram(m.shadow_program);
    glUniformMatrix4fv(glGetUniformLocation(m.shadow_program, "u_light_view_proj"), 1, GL_FALSE,
                       light.data());
    m.DrawAll(world, m.shadow_program, false);
    glDisable(GL_POLYGON_OFFSET_FILL);
    m.shadow_tick = world.tick();
    m.shadow_seed = world.status().seed;
    m.shadow_valid = true;
  }

  // Camera pass.
  Target& t = m.TargetFor(cam.width_px, cam.height_px);
  glBindFramebuffer(GL_FRAMEBUFFER, t.fbo);
  glViewport(0, 0, cam.width_px, cam.height_px);
  const GLfloat sky[] = {0.80f, 0.84f, 0.90f, 1.0f};
  const GLuint none[] = {0, 0, 0, 0};
  glClearBufferfv(GL_COLOR, 0, sky);
  glClearBufferuiv(GL_COLOR, 1, none);
  glClear(GL_DEPTH_BUFFER_BIT);
  glUseProgram(m.program);
  const Matrix4f view_proj = Projection(cam) * View(cam);
  glUniformMatrix4fv(glGetUniformLocation(m.program, "u_view_proj"), 1, GL_FALSE, view_proj.data());
  glUniformMatrix4fv(glGetUniformLocation(m.program, "u_light_view_proj"), 1, GL_FALSE,
                     light.data());
  const Eigen::Vector3f light_dir = m.light_dir.normalized().cast<float>();
  glUniform3fv(glGetUniformLocation(m.program, "u_light_dir"), 1, light_dir.data());
  const Eigen::Vector3f eye = cam.pose.translation().cast<float>();
  glUniform3fv(glGetUniformLocation(m.program, "u_eye"), 1, eye.data());
  glUniform1i(glGetUniformLocation(m.program, "u_texture"), 0);
  glUniform1i(glGetUniformLocation(m.program, "u_shadow"), 1);
  glActiveTexture(GL_TEXTURE1);
  glBindTexture(GL_TEXTURE_2D, m.shadow_map);
  m.DrawAll(world, m.program, true);

  // Read back: colour, segmentation, depth; flip rows so the top row is first.
  const int w = cam.width_px, h = cam.height_px;
  const size_t n = static_cast<size_t>(w) * static_cast<size_t>(h);
  m.rgba.resize(n * 4);
  m.depth.resize(n);
  m.segment.resize(n);
  glPixelStorei(GL_PACK_ALIGNMENT, 1);
  glReadBuffer(GL_COLOR_ATTACHMENT0);
  glReadPixels(0, 0, w, h, GL_RGBA, GL_UNSIGNED_BYTE, m.rgba.data());
  glReadBuffer(GL_COLOR_ATTACHMENT1);
  glReadPixels(0, 0, w, h, GL_RED_INTEGER, GL_UNSIGNED_SHORT, m.segment.data());
  glReadPixels(0, 0, w, h, GL_DEPTH_COMPONENT, GL_FLOAT, m.depth.data());
  SAIL_THROW_UNLESS(glGetError() == GL_NO_ERROR,
                    "renderer: OpenGL error while rendering camera " << cam.name);
  out->width_px = w;
  out->height_px = h;
  out->stamp_s = world.time_s();
  out->rgb.resize(n * 3);
  out->depth_m.resize(n);
  out->segmentation.resize(n);
  const double near = cam.near_m, far = cam.far_m;
  for (int y = 0; y < h; ++y) {
    const size_t src_row = static_cast<size_t>(h - 1 - y) * static_cast<size_t>(w);
    const size_t dst_row = static_cast<size_t>(y) * static_cast<size_t>(w);
    for (int x = 0; x < w; ++x) {
      const size_t s = src_row + static_cast<size_t>(x), d = dst_row + static_cast<size_t>(x);
      out->rgb[3 * d] = m.rgba[4 * s];
      out->rgb[3 * d + 1] = m.rgba[4 * s + 1];
      out->rgb[3 * d + 2] = m.rgba[4 * s + 2];
      // Depth buffer -> metres along the optical axis.
      const double z_ndc = 2.0 * m.depth[s] - 1.0;
      out->depth_m[d] =
          m.depth[s] >= 1.0f
              ? static_cast<float>(far)
              : static_cast<float>(2.0 * near * far / (far + near - z_ndc * (far - near)));
      out->segmentation[d] = m.segment[s];
    }
  }
}

size_t Renderer::triangles_per_frame() const { return impl_->triangles; }
const std::string& Renderer::gl_description() const { return impl_->egl.description(); }

struct VideoRecorder::Impl {
  cv::VideoWriter writer;
  int width = 0, height = 0;
  cv::Mat bgr;
};

VideoRecorder::VideoRecorder(const std::string& path, int width_px, int height_px, double fps)
    : impl_(std::make_unique<Impl>()) {
  const bool mp4 = path.size() > 4 && path.substr(path.size() - 4) == ".mp4";
  const int fourcc = mp4 ? cv::VideoWriter::fourcc('m', 'p', '4', 'v')
                         : cv::VideoWriter::fourcc('M', 'J', 'P', 'G');
  impl_->writer.open(path, fourcc, fps, cv::Size(width_px, height_px));
  SAIL_THROW_UNLESS(impl_->writer.isOpened(), "cannot open video '" << path << "' for writing");
  impl_->width = width_px;
  impl_->height = height_px;
}

VideoRecorder::~VideoRecorder() { impl_->writer.release(); }

void VideoRecorder::Add(const CameraImage& frame) {
  SAIL_THROW_UNLESS(frame.width_px == impl_->width && frame.height_px == impl_->height,
                    "video frame is " << frame.width_px << "x" << frame.height_px << ", the video "
                                      << impl_->width << "x" << impl_->height);
  cv::Mat rgb(frame.height_px, frame.width_px, CV_8UC3, const_cast<uint8_t*>(frame.rgb.data()));
  cv::cvtColor(rgb, impl_->bgr, cv::COLOR_RGB2BGR);
  impl_->writer.write(impl_->bgr);
  ++frames_;
}

void EncodeImage(const CameraImage& image, const std::string& encoding, std::vector<uint8_t>* out) {
  SAIL_THROW_UNLESS(encoding == "jpeg" || encoding == "png",
                    "image encoding must be rgb8, jpeg or png, got '" << encoding << "'");
  cv::Mat rgb(image.height_px, image.width_px, CV_8UC3, const_cast<uint8_t*>(image.rgb.data())),
      bgr;
  cv::cvtColor(rgb, bgr, cv::COLOR_RGB2BGR);
  const std::vector<int> params = encoding == "jpeg"
                                      ? std::vector<int>{cv::IMWRITE_JPEG_QUALITY, 90}
                                      : std::vector<int>{cv::IMWRITE_PNG_COMPRESSION, 1};
  SAIL_THROW_UNLESS(cv::imencode(encoding == "jpeg" ? ".jpg" : ".png", bgr, *out, params),
                    "cannot encode " << encoding);
}

void WriteImage(const CameraImage& image, const std::string& path) {
  cv::Mat rgb(image.height_px, image.width_px, CV_8UC3, const_cast<uint8_t*>(image.rgb.data()));
  cv::Mat bgr;
  cv::cvtColor(rgb, bgr, cv::COLOR_RGB2BGR);
  SAIL_THROW_UNLESS(cv::imwrite(path, bgr), "cannot write image '" << path << "'");
}

void WriteDepthImage(const CameraImage& image, const std::string& path) {
  cv::Mat mm(image.height_px, image.width_px, CV_16UC1);
  for (int y = 0; y < image.height_px; ++y)
    for (int x = 0; x < image.width_px; ++x)
      mm.at<uint16_t>(y, x) = static_cast<uint16_t>(
          std::min(65535.0, 1000.0 * image.depth_m[static_cast<size_t>(y * image.width_px + x)]));
  SAIL_THROW_UNLESS(cv::imwrite(path, mm), "cannot write depth image '" << path << "'");
}

}  // namespace sail::server
