#include "sail/common/files.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include "sail/common/check.h"

namespace sail {
namespace {

TEST(WriteTextFile, ReplacesTheFileAndNamesAPathItCannotWrite) {
  const std::string path = (std::filesystem::temp_directory_path() /
                            ("sail_files_test_" + std::to_string(::getpid()) + ".txt"))
                               .string();
  WriteTextFile(path, "a longer first text\n");
  WriteTextFile(path, "second\n");
  std::ifstream in(path);
  std::stringstream text;
  text << in.rdbuf();
  EXPECT_EQ(text.str(), "second\n");
  std::filesystem::remove(path);
  try {
    WriteTextFile("/nonexistent-dir/x.txt", "x");
    ADD_FAILURE() << "a file in a folder that does not exist was written";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("cannot write '/nonexistent-dir/x.txt'"),
              std::string::npos)
        << e.what();
  }
}

}  // namespace
}  // namespace sail
