// ChildProcess: a spawned process's log, its exit, and waiting for a line.
#include "sail/common/child_process.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <string>

namespace sail {
namespace {

std::string LogPath(const char* name) {
  return "/tmp/sail_child_test_" + std::to_string(::getpid()) + "_" + name + ".log";
}

TEST(ChildProcess, WaitForLogSeesALineWrittenLate) {
  ChildProcess p({"/bin/sh", "-c", "sleep 0.3; echo ready; sleep 5"}, LogPath("late"));
  ASSERT_TRUE(p.started());
  EXPECT_TRUE(p.WaitForLog("ready", 10.0)) << p.log();
  EXPECT_TRUE(p.running());
}

TEST(ChildProcess, WaitForLogGivesUpWhenTheProcessEndsWithoutTheLine) {
  ChildProcess p({"/bin/sh", "-c", "echo refused; exit 3"}, LogPath("ended"));
  ASSERT_TRUE(p.started());
  EXPECT_FALSE(p.WaitForLog("ready", 10.0));
  EXPECT_FALSE(p.running());
  EXPECT_EQ(p.exit_code(), 3);
  EXPECT_NE(p.log().find("refused"), std::string::npos);
}

TEST(ChildProcess, WaitForLogTimesOut) {
  ChildProcess p({"/bin/sh", "-c", "sleep 5"}, LogPath("silent"));
  ASSERT_TRUE(p.started());
  EXPECT_FALSE(p.WaitForLog("ready", 0.2));
  EXPECT_TRUE(p.running());
}

}  // namespace
}  // namespace sail
