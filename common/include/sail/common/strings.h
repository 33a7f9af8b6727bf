// Small string helpers shared by messages and tables.
#pragma once

#include <string>
#include <vector>

namespace sail {

// items joined with `separator` between consecutive ones ("" for none).
std::string Join(const std::vector<std::string>& items, const std::string& separator = ", ");

// The non-empty items of a comma-separated list ("a,,b" -> {"a", "b"}).
std::vector<std::string> SplitList(const std::string& list);

}  // namespace sail
