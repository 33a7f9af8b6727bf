#include "sail/common/files.h"

#include <fstream>

#include "sail/common/check.h"

namespace sail {

void WriteTextFile(const std::string& path, const std::string& text) {
  std::ofstream out(path, std::ios::binary);
  out << text;
  SAIL_THROW_UNLESS(out.good(), "cannot write '" << path << "'");
}

}  // namespace sail
