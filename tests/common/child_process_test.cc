// ChildProcess: a spawned process's log, its exit, and waiting for a line.
#include "sail/common/child_process.h"

#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <fstream>
#include <stdexcept>
#include <string>
#include <thread>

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

TEST(ChildProcess, AMissingExecutableIsNotStarted) {
  ChildProcess p({"/nonexistent/sail-server"}, LogPath("missing"));
  EXPECT_FALSE(p.started());
  EXPECT_FALSE(p.running());
}

// True once `pid` has ended: gone, or a zombie nobody reaped yet.
bool Ended(pid_t pid) {
  std::ifstream stat("/proc/" + std::to_string(pid) + "/stat");
  std::string pid_field, name, state;
  if (!(stat >> pid_field >> name >> state)) return true;
  return state == "Z" || state == "X";
}

// A `sail eval` killed with SIGKILL runs no destructor; its servers must
// still not outlive it.
TEST(ChildProcess, EndsWhenItsParentIsKilled) {
  const std::string pid_file = LogPath("grandchild_pid");
  std::remove(pid_file.c_str());
  const pid_t parent = ::fork();
  ASSERT_GE(parent, 0);
  if (parent == 0) {
    ChildProcess p({"/bin/sh", "-c",
                    "echo $$ > " + pid_file + ".tmp && mv " + pid_file + ".tmp " + pid_file +
                        " && exec sleep 60"},
                   LogPath("grandchild"));
    ::sleep(60);
    ::_exit(0);
  }
  pid_t grandchild = -1;
  for (int i = 0; i < 500 && grandchild < 0; ++i) {
    std::ifstream in(pid_file);
    if (!(in >> grandchild)) grandchild = -1;
    if (grandchild < 0) std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  ASSERT_GT(grandchild, 0) << "the child never started";
  EXPECT_FALSE(Ended(grandchild));
  ::kill(parent, SIGKILL);
  ::waitpid(parent, nullptr, 0);
  bool ended = false;
  for (int i = 0; i < 500 && !ended; ++i) {
    ended = Ended(grandchild);
    if (!ended) std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  EXPECT_TRUE(ended) << "pid " << grandchild << " outlived its killed parent";
  if (!ended) ::kill(grandchild, SIGKILL);
  std::remove(pid_file.c_str());
}

TEST(RunIsolated, TellsAReturnAThrowACrashAndAHangApart) {
  EXPECT_EQ(RunIsolated([] {}, 10).end, IsolatedRun::End::kReturned);
  const IsolatedRun threw = RunIsolated([] { throw std::runtime_error("refused: bad file"); }, 10);
  EXPECT_EQ(threw.end, IsolatedRun::End::kThrew);
  EXPECT_EQ(threw.error, "refused: bad file");
  const IsolatedRun crashed = RunIsolated([] { ::raise(SIGSEGV); }, 10);
  EXPECT_EQ(crashed.end, IsolatedRun::End::kCrashed);
  // Under AddressSanitizer its handler reports the SIGSEGV and aborts
  // (abort_on_error=1) or exits 1; without it the signal ends the child.
  EXPECT_TRUE(crashed.signal == SIGSEGV || crashed.signal == SIGABRT || crashed.exit_code == 1)
      << "signal " << crashed.signal << ", exit code " << crashed.exit_code;
  // A sanitizer reports by exiting 1: a crash too, not a thrown error.
  const IsolatedRun reported = RunIsolated([] { ::_exit(1); }, 10);
  EXPECT_EQ(reported.end, IsolatedRun::End::kCrashed);
  EXPECT_EQ(reported.exit_code, 1);
  const auto start = std::chrono::steady_clock::now();
  EXPECT_EQ(RunIsolated([] { ::pause(); }, 0.2).end, IsolatedRun::End::kTimedOut);
  EXPECT_LT(std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count(), 5.0);
}

// Nothing the child does reaches this process: its memory is its own.
TEST(RunIsolated, TheChildsWritesStayInTheChild) {
  int value = 1;
  RunIsolated([&] { value = 2; }, 10);
  EXPECT_EQ(value, 1);
}

TEST(FindExecutable, FindsAProgramOnPathAndNothingForANameThatIsNone) {
  const std::string sh = FindExecutable("sh");
  ASSERT_FALSE(sh.empty());
  EXPECT_EQ(::access(sh.c_str(), X_OK), 0) << sh;
  EXPECT_EQ(FindExecutable("sail-no-such-program"), "");
}

}  // namespace
}  // namespace sail
