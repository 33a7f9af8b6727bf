#include "sail/common/strings.h"

#include <gtest/gtest.h>

namespace sail {
namespace {

TEST(Join, PutsTheSeparatorBetweenItemsOnly) {
  EXPECT_EQ(Join({}), "");
  EXPECT_EQ(Join({"a"}), "a");
  EXPECT_EQ(Join({"a", "b", "c"}), "a, b, c");
  EXPECT_EQ(Join({"a", "", "c"}, ","), "a,,c") << "empty items keep their place";
}

TEST(SplitList, KeepsTheNonEmptyItemsInOrder) {
  EXPECT_EQ(SplitList("dp,sail"), (std::vector<std::string>{"dp", "sail"}));
  EXPECT_EQ(SplitList("a,,b,"), (std::vector<std::string>{"a", "b"}));
  EXPECT_TRUE(SplitList("").empty());
  EXPECT_TRUE(SplitList(",").empty());
}

}  // namespace
}  // namespace sail
