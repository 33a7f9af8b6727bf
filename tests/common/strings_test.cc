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

}  // namespace
}  // namespace sail
