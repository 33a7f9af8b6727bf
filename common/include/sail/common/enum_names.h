// Strings that select behaviour are parsed once, where they enter (YAML,
// JSON, the command line), into enums; code past that boundary compares
// values. Each enum lists its names in one table, a specialisation of
// EnumNames next to the enum:
//
//   enum class Transport { kProcess, kDds };
//   template <>
//   struct EnumNames<Transport> {
//     static constexpr const char* kWhat = "transport";
//     static constexpr std::array<std::pair<Transport, const char*>, 2> kNames = {
//         {{Transport::kProcess, "process"}, {Transport::kDds, "dds"}}};
//   };
//
// ParseEnum<Transport>("dds") is Transport::kDds; an unknown name throws
// sail::Error with every valid one: "transport must be 'process' or 'dds',
// got 'tcp'". yaml::Get reads an enum field through the same table.
#pragma once

#include <array>
#include <sstream>
#include <string>
#include <string_view>
#include <utility>

#include "sail/common/check.h"

namespace sail {

template <typename E>
struct EnumNames;  // specialised for each enum: kWhat and kNames

// "'a', 'b' or 'c'": the valid names of E, for messages and --help.
template <typename E>
std::string EnumNameList() {
  std::ostringstream out;
  const auto& names = EnumNames<E>::kNames;
  for (size_t i = 0; i < names.size(); ++i)
    out << (i == 0 ? "" : i + 1 == names.size() ? " or " : ", ") << "'" << names[i].second << "'";
  return out.str();
}

// The value named `name`; throws sail::Error naming what E selects, the
// valid names and `name`.
template <typename E>
E ParseEnum(std::string_view name) {
  for (const auto& [value, n] : EnumNames<E>::kNames)
    if (name == n) return value;
  SAIL_THROW(EnumNames<E>::kWhat << " must be " << EnumNameList<E>() << ", got '" << name << "'");
}

// The name of `value` (its entry in the table; every value has one).
template <typename E>
const char* EnumName(E value) {
  for (const auto& [v, n] : EnumNames<E>::kNames)
    if (v == value) return n;
  SAIL_THROW("internal: " << EnumNames<E>::kWhat << " value " << static_cast<int>(value)
                          << " has no name");
}

}  // namespace sail
