// Loading and validating URDF robot descriptions (urdfdom).
#pragma once

#include <memory>
#include <string>
#include <vector>

#include <urdf_model/model.h>

namespace sail::robots {

// A parsed, validated URDF file.
struct Urdf {
  std::string path;       // the file it came from
  std::string directory;  // mesh file names resolve against this
  std::string xml;        // the text it was parsed from
  std::shared_ptr<const urdf::ModelInterface> model;
};

// Parses and validates `path`. Throws sail::Error naming the file and the
// offending element when: the file is missing or unreadable, the XML is
// malformed (with its line), the link/joint graph is not a tree (kinematic
// loop, two roots, a joint naming a link that does not exist), a movable joint lacks <limit> or has
// a non-positive effort/velocity limit or lower >= upper, a joint type other than fixed, revolute,
// continuous or prismatic appears, or a mesh file does not exist.
Urdf LoadUrdf(const std::string& path);

// The same checks on URDF text that came from elsewhere (a world's
// description topic), as if read from `path`: errors name it, and mesh file
// names resolve against its folder, where the meshes must exist.
Urdf ParseUrdf(const std::string& xml, const std::string& path);

// Absolute path of a <mesh filename="..."> of `urdf`: relative names resolve
// against the URDF's folder, "file://" prefixes are stripped. Throws for
// "package://" names (no ROS package path exists here).
std::string ResolveMeshPath(const Urdf& urdf, const std::string& filename);

// Every mesh file referenced by the URDF (visual and collision), resolved.
std::vector<std::string> MeshPaths(const Urdf& urdf);

}  // namespace sail::robots
