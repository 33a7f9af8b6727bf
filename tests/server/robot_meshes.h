// The mesh files of every robot description the project ships
// (robots/<robot>/meshes/*), for tests that check each of them.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

namespace sail::server::testing {

inline std::vector<std::string> RobotMeshFiles(const std::string& data_dir) {
  std::vector<std::string> files;
  for (const auto& robot : std::filesystem::directory_iterator(data_dir + "/robots")) {
    if (!std::filesystem::is_directory(robot.path() / "meshes")) continue;
    for (const auto& f : std::filesystem::directory_iterator(robot.path() / "meshes"))
      files.push_back(f.path().string());
  }
  return files;
}

}  // namespace sail::server::testing
