#include "sail/robots/urdf.h"

#include <console_bridge/console.h>
#include <tinyxml2.h>
#include <urdf_parser/urdf_parser.h>

#include <Eigen/Eigenvalues>
#include <cmath>
#include <cstdlib>

#include <filesystem>
#include <fstream>
#include <map>
#include <mutex>
#include <set>
#include <sstream>

#include "sail/common/check.h"

namespace sail::robots {
namespace {

namespace fs = std::filesystem;

// Collects what urdfdom reports through console_bridge while one parse runs,
// so the reasons reach the exception instead of stderr.
class CaptureHandler : public console_bridge::OutputHandler {
 public:
  void log(const std::string& text, console_bridge::LogLevel level, const char* /*filename*/,
           int /*line*/) override {
    if (level >= console_bridge::CONSOLE_BRIDGE_LOG_WARN) {
      if (!messages.empty()) messages += "; ";
      messages += text;
    }
  }
  std::string messages;
};

std::string ReadFile(const std::string& path) {
  SAIL_THROW_UNLESS(fs::exists(path), "robot description '" << path << "' does not exist");
  std::ifstream in(path);
  SAIL_THROW_UNLESS(in.good(), "robot description '" << path << "' cannot be read");
  std::stringstream buffer;
  buffer << in.rdbuf();
  return buffer.str();
}

// urdfdom with console_bridge messages captured; one parse at a time because
// console_bridge's handler is process-global.
urdf::ModelInterfaceSharedPtr Parse(const std::string& path, const std::string& xml) {
  static std::mutex mutex;
  std::lock_guard<std::mutex> lock(mutex);
  CaptureHandler handler;
  console_bridge::useOutputHandler(&handler);
  urdf::ModelInterfaceSharedPtr model;
  try {
    model = urdf::parseURDF(xml);
  } catch (const std::exception& e) {
    handler.messages += std::string(handler.messages.empty() ? "" : "; ") + e.what();
  }
  console_bridge::restorePreviousOutputHandler();
  SAIL_THROW_UNLESS(model != nullptr,
                    "robot description '"
                        << path << "' is not a valid URDF: "
                        << (handler.messages.empty() ? "parse failed" : handler.messages));
  return model;
}

// The link/joint graph must be a tree. Checked on the raw XML, before
// urdfdom builds its model: urdfdom leaks its half-built link graph when it
// meets a cycle, and it cannot say on which line the problem is.
// Every number the model reads must be a finite number as written: urdfdom
// reads "nan", "inf" or "1e999" as 0 or infinity without a word, so a link
// whose mass says nan would be refused as "mass 0", or not at all.
void CheckNumbers(const std::string& path, const tinyxml2::XMLElement* e) {
  static const std::set<std::string> kNumeric = {
      "value",    "xyz",     "rpy",      "ixx",        "ixy",    "ixz",   "iyy",   "iyz",
      "izz",      "radius",  "length",   "size",       "scale",  "lower", "upper", "effort",
      "velocity", "damping", "friction", "multiplier", "offset", "rgba"};
  for (const tinyxml2::XMLAttribute* a = e->FirstAttribute(); a; a = a->Next()) {
    if (!kNumeric.count(a->Name()) || std::string(e->Name()) == "texture") continue;
    std::istringstream tokens(a->Value());
    std::string token;
    while (tokens >> token) {
      char* end = nullptr;
      const double v = std::strtod(token.c_str(), &end);
      SAIL_THROW_UNLESS(end && *end == '\0' && std::isfinite(v),
                        "robot description '" << path << "', line " << e->GetLineNum() << ": <"
                                              << e->Name() << " " << a->Name() << "=\""
                                              << a->Value() << "\">: '" << token
                                              << "' is not a finite number");
    }
  }
  for (auto* c = e->FirstChildElement(); c; c = c->NextSiblingElement()) CheckNumbers(path, c);
}

constexpr size_t kMaxLinks = 512;

void CheckTreeStructure(const std::string& path, const std::string& xml) {
  tinyxml2::XMLDocument doc;
  SAIL_THROW_UNLESS(doc.Parse(xml.c_str(), xml.size()) == tinyxml2::XML_SUCCESS,
                    "robot description '" << path << "' is not valid XML: line "
                                          << doc.ErrorLineNum() << ": " << doc.ErrorStr());
  const tinyxml2::XMLElement* robot = doc.FirstChildElement("robot");
  SAIL_THROW_UNLESS(robot != nullptr, "robot description '" << path << "' has no <robot> element");
  CheckNumbers(path, robot);
  std::set<std::string> links;
  for (auto* l = robot->FirstChildElement("link"); l; l = l->NextSiblingElement("link")) {
    const char* name = l->Attribute("name");
    SAIL_THROW_UNLESS(name != nullptr, "robot description '" << path << "', line "
                                                             << l->GetLineNum()
                                                             << ": <link> without a name");
    links.insert(name);
    // Robots have tens of links; the model and the simulator walk the tree
    // recursively, so a chain of many thousands would overflow the stack
    // (found by fuzz/urdf_fuzzer).
    SAIL_THROW_UNLESS(links.size() <= kMaxLinks,
                      "robot description '" << path << "' has more than " << kMaxLinks << " links");
    // urdfdom drops a <visual> or <collision> whose <geometry> it cannot read
    // (empty, or an unknown shape) and accepts the link without it: a part
    // of the robot would silently vanish from collisions or images.
    for (const char* kind : {"visual", "collision"})
      for (auto* e = l->FirstChildElement(kind); e; e = e->NextSiblingElement(kind)) {
        const tinyxml2::XMLElement* g = e->FirstChildElement("geometry");
        int shapes = 0;
        for (auto* c = g ? g->FirstChildElement() : nullptr; c; c = c->NextSiblingElement()) {
          const std::string shape = c->Name();
          SAIL_THROW_UNLESS(
              shape == "box" || shape == "cylinder" || shape == "sphere" || shape == "mesh",
              "robot description '" << path << "', line " << c->GetLineNum() << ", link '" << name
                                    << "': unknown shape <" << shape
                                    << "> (box, cylinder, sphere or mesh)");
          ++shapes;
        }
        SAIL_THROW_UNLESS(shapes == 1, "robot description '"
                                           << path << "', line " << e->GetLineNum() << ", link '"
                                           << name << "': a <" << kind << "> needs a <geometry> "
                                           << "with one shape, it has " << shapes);
      }
  }
  std::map<std::string, std::string> parent_joint_of, parent_link_of;
  for (auto* j = robot->FirstChildElement("joint"); j; j = j->NextSiblingElement("joint")) {
    const char* name = j->Attribute("name");
    const std::string where = "robot description '" + path + "', line " +
                              std::to_string(j->GetLineNum()) + ", joint '" + (name ? name : "") +
                              "'";
    const auto* parent = j->FirstChildElement("parent");
    const auto* child = j->FirstChildElement("child");
    SAIL_THROW_UNLESS(
        name && parent && child && parent->Attribute("link") && child->Attribute("link"),
        where << ": a joint needs a name, <parent link=...> and <child link=...>");
    const std::string parent_link = parent->Attribute("link"),
                      child_link = child->Attribute("link");
    SAIL_THROW_UNLESS(links.count(parent_link),
                      where << ": parent link '" << parent_link << "' does not exist");
    SAIL_THROW_UNLESS(links.count(child_link),
                      where << ": child link '" << child_link << "' does not exist");
    parent_link_of[child_link] = parent_link;
    auto [it, inserted] = parent_joint_of.emplace(child_link, name);
    SAIL_THROW_UNLESS(inserted, where << ": link '" << child_link
                                      << "' is already the child of joint '" << it->second
                                      << "' (kinematic loop; URDF must be a tree)");
  }
  std::vector<std::string> roots;
  for (const auto& l : links)
    if (!parent_joint_of.count(l)) roots.push_back(l);
  SAIL_THROW_UNLESS(
      !roots.empty(),
      "robot description '" << path << "': every link has a parent (kinematic loop; no root link)");
  SAIL_THROW_UNLESS(roots.size() == 1, "robot description '" << path << "': " << roots.size()
                                                             << " root links ('" << roots[0]
                                                             << "', '" << roots[1]
                                                             << "', ...); URDF must be one tree");
  // One root and one parent per link still allows a loop beside the tree
  // (a -> b -> a, neither reachable from the root); the model's recursive
  // walk from a base link inside it would never end. Up the parents from
  // every link: each walk must end at the root, and a link met twice is on
  // a loop.
  for (const auto& l : links) {
    std::set<std::string> seen = {l};
    std::string on_loop = l;
    bool loops = false;
    while (!loops && parent_link_of.count(on_loop)) {
      on_loop = parent_link_of.at(on_loop);
      loops = !seen.insert(on_loop).second;
    }
    if (!loops) continue;
    std::string loop = "'" + on_loop + "'";
    for (std::string x = parent_link_of.at(on_loop); x != on_loop; x = parent_link_of.at(x))
      loop += ", '" + x + "'";
    SAIL_THROW("robot description '" << path << "': links " << loop
                                     << " form a kinematic loop beside the tree, not below the "
                                        "root link '"
                                     << roots[0] << "' (through joint '"
                                     << parent_joint_of.at(on_loop) << "'); URDF must be one tree");
  }
}

// A pose that places a body at most 100 m away: anything beyond is a typo or
// a corrupt file, and 1e308 turns every dynamics term into inf or NaN.
void CheckPose(const std::string& where, const char* what, const urdf::Pose& p) {
  constexpr double kMaxOffset_m = 100.0;
  const double v[] = {p.position.x, p.position.y, p.position.z, p.rotation.x,
                      p.rotation.y, p.rotation.z, p.rotation.w};
  for (double x : v)
    SAIL_THROW_UNLESS(std::isfinite(x), where << ": " << what << " has a non-finite value");
  const double r = std::sqrt(p.position.x * p.position.x + p.position.y * p.position.y +
                             p.position.z * p.position.z);
  SAIL_THROW_UNLESS(r <= kMaxOffset_m, where << ": " << what << " is " << r << " m away, more than "
                                             << kMaxOffset_m << " m");
}

void CheckJoint(const std::string& path, const urdf::Joint& joint) {
  const std::string where = "robot description '" + path + "', joint '" + joint.name + "'";
  CheckPose(where, "<origin>", joint.parent_to_joint_origin_transform);
  switch (joint.type) {
    case urdf::Joint::FIXED:
      return;
    case urdf::Joint::REVOLUTE:
    case urdf::Joint::CONTINUOUS:
    case urdf::Joint::PRISMATIC:
      break;
    default:
      SAIL_THROW(where << ": unsupported joint type (only fixed, revolute, continuous and "
                          "prismatic joints are simulated)");
  }
  SAIL_THROW_UNLESS(joint.limits != nullptr,
                    where << ": movable joint has no <limit> (effort and velocity are required)");
  SAIL_THROW_UNLESS(std::isfinite(joint.limits->effort) && joint.limits->effort > 0,
                    where << ": <limit effort> must be positive, got " << joint.limits->effort);
  SAIL_THROW_UNLESS(std::isfinite(joint.limits->velocity) && joint.limits->velocity > 0,
                    where << ": <limit velocity> must be positive, got " << joint.limits->velocity);
  if (joint.type != urdf::Joint::CONTINUOUS) {
    SAIL_THROW_UNLESS(joint.limits->lower < joint.limits->upper,
                      where << ": <limit lower> (" << joint.limits->lower
                            << ") must be below upper (" << joint.limits->upper << ")");
  }
  const auto& a = joint.axis;
  SAIL_THROW_UNLESS(std::isfinite(a.x) && std::isfinite(a.y) && std::isfinite(a.z),
                    where << ": <axis> has a non-finite value");
  SAIL_THROW_UNLESS(a.x * a.x + a.y * a.y + a.z * a.z > 1e-12, where << ": <axis> is zero");
}

// A link's mass and inertia must be physical: positive finite mass, a
// symmetric positive-definite inertia whose principal moments satisfy the
// triangle inequality (each at most the sum of the other two). A link
// without <inertial> is massless and allowed (urdf's default for fixed
// frames).
void CheckLink(const std::string& path, const urdf::Link& link) {
  const std::string where = "robot description '" + path + "', link '" + link.name + "'";
  // Every shape has a geometry with positive, finite sizes (a zero box
  // collides with nothing and renders as nothing).
  const auto check_geometry = [&where](const urdf::GeometrySharedPtr& g, const char* kind) {
    SAIL_THROW_UNLESS(g, where << ": a <" << kind << "> without <geometry>");
    const auto positive = [](double x) { return std::isfinite(x) && x > 0 && x <= 100; };
    bool ok = true;
    switch (g->type) {
      case urdf::Geometry::BOX: {
        const auto& b = static_cast<const urdf::Box&>(*g);
        ok = positive(b.dim.x) && positive(b.dim.y) && positive(b.dim.z);
        break;
      }
      case urdf::Geometry::CYLINDER: {
        const auto& c = static_cast<const urdf::Cylinder&>(*g);
        ok = positive(c.radius) && positive(c.length);
        break;
      }
      case urdf::Geometry::SPHERE:
        ok = positive(static_cast<const urdf::Sphere&>(*g).radius);
        break;
      case urdf::Geometry::MESH: {
        const auto& m = static_cast<const urdf::Mesh&>(*g);
        ok = positive(m.scale.x) && positive(m.scale.y) && positive(m.scale.z);
        break;
      }
    }
    SAIL_THROW_UNLESS(ok, where << ": <" << kind
                                << "> geometry sizes (or mesh scale) must be positive and finite");
  };
  for (const auto& v : link.visual_array)
    if (v) {
      check_geometry(v->geometry, "visual");
      CheckPose(where, "<visual><origin>", v->origin);
    }
  for (const auto& c : link.collision_array)
    if (c) {
      check_geometry(c->geometry, "collision");
      CheckPose(where, "<collision><origin>", c->origin);
    }
  if (!link.inertial) return;
  const urdf::Inertial& in = *link.inertial;
  CheckPose(where, "<inertial><origin>", in.origin);
  SAIL_THROW_UNLESS(std::isfinite(in.mass) && in.mass > 0 && in.mass <= 1e4,
                    where << ": <mass value> must be in (0, 10000] kg, got " << in.mass);
  Eigen::Matrix3d I;
  I << in.ixx, in.ixy, in.ixz, in.ixy, in.iyy, in.iyz, in.ixz, in.iyz, in.izz;
  SAIL_THROW_UNLESS(I.allFinite(), where << ": <inertia> has a non-finite value");
  const Eigen::Vector3d m = Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d>(I).eigenvalues();
  SAIL_THROW_UNLESS(m.minCoeff() > 0, where << ": <inertia> is not positive definite (principal "
                                               "moments "
                                            << m.transpose() << " kg m^2)");
  const double tol = 1e-9 * m.sum();
  SAIL_THROW_UNLESS(m[2] <= m[0] + m[1] + tol,
                    where << ": <inertia> violates the triangle inequality (principal moments "
                          << m.transpose()
                          << " kg m^2: the largest exceeds the sum of the others)");
}

template <typename Element>
void CollectMeshes(const Urdf& urdf, const std::string& link, const char* kind,
                   const std::vector<std::shared_ptr<Element>>& elements,
                   std::vector<std::string>* out) {
  for (const auto& element : elements) {
    if (!element || !element->geometry || element->geometry->type != urdf::Geometry::MESH) continue;
    const auto& mesh = static_cast<const urdf::Mesh&>(*element->geometry);
    const std::string resolved = ResolveMeshPath(urdf, mesh.filename);
    SAIL_THROW_UNLESS(fs::exists(resolved), "robot description '"
                                                << urdf.path << "', link '" << link << "' " << kind
                                                << " mesh '" << mesh.filename
                                                << "' not found (looked for " << resolved << ")");
    out->push_back(resolved);
  }
}

}  // namespace

std::string ResolveMeshPath(const Urdf& urdf, const std::string& filename) {
  SAIL_THROW_UNLESS(filename.rfind("package://", 0) != 0,
                    "robot description '" << urdf.path << "': mesh '" << filename
                                          << "' uses package://, which needs ROS; use a path "
                                             "relative to the URDF file");
  SAIL_THROW_UNLESS(!filename.empty(),
                    "robot description '" << urdf.path << "': a mesh has an empty filename");
  std::string name = filename;
  if (name.rfind("file://", 0) == 0) name = name.substr(7);
  fs::path p(name);
  if (p.is_relative()) p = fs::path(urdf.directory) / p;
  p = p.lexically_normal();
  // A robot's meshes live in its own folder: a description must not make
  // the server read arbitrary files (file:///etc/passwd, ../../..).
  const fs::path rel = p.lexically_relative(fs::path(urdf.directory).lexically_normal());
  SAIL_THROW_UNLESS(!rel.empty() && *rel.begin() != "..",
                    "robot description '" << urdf.path << "': mesh '" << filename
                                          << "' is outside the robot's folder " << urdf.directory
                                          << " (meshes must be under it)");
  return p.string();
}

std::vector<std::string> MeshPaths(const Urdf& urdf) {
  std::vector<std::string> paths;
  for (const auto& [name, link] : urdf.model->links_) {
    CollectMeshes(urdf, name, "visual", link->visual_array, &paths);
    CollectMeshes(urdf, name, "collision", link->collision_array, &paths);
  }
  return paths;
}

Urdf LoadUrdf(const std::string& path) { return ParseUrdf(ReadFile(path), path); }

Urdf ParseUrdf(const std::string& xml, const std::string& path) {
  Urdf urdf;
  urdf.path = path;
  urdf.directory = fs::absolute(fs::path(path)).parent_path().string();
  urdf.xml = xml;
  CheckTreeStructure(path, xml);
  urdf::ModelInterfaceSharedPtr model = Parse(path, xml);
  for (const auto& [name, joint] : model->joints_) CheckJoint(path, *joint);
  for (const auto& [name, link] : model->links_) CheckLink(path, *link);
  urdf.model = model;
  MeshPaths(urdf);  // throws on the first missing mesh
  return urdf;
}

}  // namespace sail::robots
