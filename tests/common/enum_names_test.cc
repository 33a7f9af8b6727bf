#include "sail/common/enum_names.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "../temp_path.h"
#include "sail/common/yaml.h"

namespace sail {
namespace test_enum {
enum class Fruit { kApple, kPear, kPlum };
}  // namespace test_enum

template <>
struct EnumNames<test_enum::Fruit> {
  static constexpr const char* kWhat = "fruit";
  static constexpr std::array<std::pair<test_enum::Fruit, const char*>, 3> kNames = {
      {{test_enum::Fruit::kApple, "apple"},
       {test_enum::Fruit::kPear, "pear"},
       {test_enum::Fruit::kPlum, "plum"}}};
};

namespace {

using test_enum::Fruit;

TEST(EnumNames, ParsesEachNameAndNamesEachValue) {
  for (const auto& [value, name] : EnumNames<Fruit>::kNames) {
    EXPECT_EQ(ParseEnum<Fruit>(name), value);
    EXPECT_STREQ(EnumName(value), name);
  }
  EXPECT_EQ(EnumNameList<Fruit>(), "'apple', 'pear' or 'plum'");
}

TEST(EnumNames, AnUnknownNameListsTheValidOnes) {
  try {
    ParseEnum<Fruit>("Pear");
    ADD_FAILURE() << "parsed a name in another case";
  } catch (const Error& e) {
    EXPECT_STREQ(e.what(), "fruit must be 'apple', 'pear' or 'plum', got 'Pear'");
  }
  EXPECT_THROW(ParseEnum<Fruit>(""), Error);
}

TEST(EnumNames, YamlReadsAnEnumByNameAndSaysWhereABadOneIs) {
  const std::string path = sail::testing::TempPath("enum.yaml");
  std::ofstream(path, std::ios::trunc) << "a: plum\nb: cherry\n";
  const YAML::Node n = yaml::LoadFile(path, "test");
  EXPECT_EQ(yaml::Get<Fruit>(n, "a", path), Fruit::kPlum);
  EXPECT_EQ(yaml::GetOr(n, "c", path, Fruit::kPear), Fruit::kPear);
  try {
    yaml::Get<Fruit>(n, "b", path);
    ADD_FAILURE() << "read an unknown fruit";
  } catch (const Error& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("line 2"), std::string::npos) << m;
    EXPECT_NE(m.find("got 'cherry'"), std::string::npos) << m;
  }
  std::filesystem::remove(path);
}

}  // namespace
}  // namespace sail
