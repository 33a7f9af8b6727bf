// A path under the temporary directory that is this test process's own.
// ctest runs every test case as its own process, two at a time, so a fixed
// name shared by two cases of one file is a race: the pid keeps them apart.
#pragma once

#include <unistd.h>

#include <filesystem>
#include <string>

namespace sail::testing {

// `stem` may end with an extension ("bad.yaml"); the pid goes before the
// name so the extension stays last.
inline std::string TempPath(const std::string& stem) {
  return (std::filesystem::temp_directory_path() /
          ("sail_" + std::to_string(::getpid()) + "_" + stem))
      .string();
}

}  // namespace sail::testing
