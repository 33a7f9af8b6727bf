// Whole text files written in one call.
#pragma once

#include <string>

namespace sail {

// Writes `text` to `path`, replacing what was there; throws sail::Error
// naming the path when it cannot be written.
void WriteTextFile(const std::string& path, const std::string& text);

}  // namespace sail
