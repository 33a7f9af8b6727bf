// DDS over iceoryx shared memory between processes of one host, with a RouDi
// this test starts (and stops). The test process itself never joins a
// shared-memory domain: a stopping RouDi sends SIGTERM to every process
// registered with it (sail/protocol/shared_memory.h).
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <memory>
#include <string>
#include <vector>

#include "../test_domain.h"
#include "sail/common/child_process.h"
#include "sail/protocol/shared_memory.h"

namespace sail {
namespace {

namespace fs = std::filesystem;

class SharedMemory : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    roudi_ = std::make_unique<protocol::RouDiDaemon>("/tmp/sail_shm_test_roudi_" +
                                                     std::to_string(::getpid()) + ".log");
  }
  static void TearDownTestSuite() { roudi_.reset(); }
  static std::unique_ptr<protocol::RouDiDaemon> roudi_;
};
std::unique_ptr<protocol::RouDiDaemon> SharedMemory::roudi_;

std::string Log(const std::string& name) {
  return "/tmp/sail_shm_test_" + name + "_" + std::to_string(::getpid()) + ".log";
}

TEST_F(SharedMemory, StatesAndFramesCrossBetweenProcessesUnchanged) {
  ASSERT_TRUE(protocol::RouDiRunning());
  const std::string domain = std::to_string(testing::ClaimTestDomain());
  ChildProcess echo({SAIL_SHM_PEER, "echo", domain, "20"}, Log("echo"));
  ChildProcess probe({SAIL_SHM_PEER, "probe", domain, "20"}, Log("probe"));
  ASSERT_TRUE(probe.Wait(60.0)) << probe.log();
  ASSERT_TRUE(echo.Wait(60.0)) << echo.log();
  EXPECT_EQ(probe.exit_code(), 0) << probe.log();
  EXPECT_EQ(echo.exit_code(), 0) << echo.log();
  EXPECT_NE(probe.log().find("20 of 20 states, 20 of 20 frames and 20 of 20 chunks came back "
                             "unchanged"),
            std::string::npos)
      << probe.log();
  // Every reader and writer on both sides took the shared-memory path, and
  // the image chunks were written and read in place.
  EXPECT_NE(probe.log().find("writers yes yes yes, readers yes yes yes; chunks in place: writer "
                             "yes, reader yes"),
            std::string::npos)
      << probe.log();
  EXPECT_NE(echo.log().find("readers yes yes yes, writers yes yes yes; chunks in place: reader "
                            "yes, writer yes"),
            std::string::npos)
      << echo.log();
}

// iceoryx does not keep DDS domains apart, so a second domain on the host
// gets UDP while the first holds shared memory; both work.
TEST_F(SharedMemory, ASecondDomainOnTheHostGetsUdpAndBothWork) {
  const int first = testing::ClaimTestDomain();
  ChildProcess echo_a({SAIL_SHM_PEER, "echo", std::to_string(first), "20"}, Log("echo_a"));
  ASSERT_TRUE(echo_a.WaitForLog("domain on shared memory: yes", 30.0)) << echo_a.log();
  ChildProcess probe_a({SAIL_SHM_PEER, "probe", std::to_string(first), "20"}, Log("probe_a"));
  ChildProcess echo_b({SAIL_SHM_PEER, "echo", std::to_string(first + 1), "20"}, Log("echo_b"));
  ChildProcess probe_b({SAIL_SHM_PEER, "probe", std::to_string(first + 1), "20"}, Log("probe_b"));
  for (ChildProcess* p : {&probe_a, &probe_b, &echo_a, &echo_b}) {
    ASSERT_TRUE(p->Wait(60.0)) << p->log();
    EXPECT_EQ(p->exit_code(), 0) << p->log();
  }
  EXPECT_NE(probe_a.log().find("writers yes yes yes, readers yes yes yes"), std::string::npos)
      << probe_a.log();
  EXPECT_NE(probe_b.log().find("domain on shared memory: no"), std::string::npos) << probe_b.log();
  EXPECT_NE(probe_b.log().find("taken by domain " + std::to_string(first)), std::string::npos)
      << probe_b.log();
  // Over UDP the chunks still arrive whole (the fixed-size array).
  EXPECT_NE(probe_b.log().find("20 of 20 states, 20 of 20 frames and 20 of 20 chunks came back "
                               "unchanged"),
            std::string::npos)
      << probe_b.log();
  EXPECT_NE(probe_b.log().find("chunks in place: writer no, reader no"), std::string::npos)
      << probe_b.log();
}

// A client on the server's host reads a camera's frames in place from
// shared memory (image_chunk), as many as a client over UDP deserialises
// from the image topic, and the server serves both at once.
TEST_F(SharedMemory, AClientOnTheServersHostReadsTheFramesInPlace) {
  const std::string domain = std::to_string(testing::ClaimTestDomain());
  ChildProcess server({SAIL_EXECUTABLE, "server", "--domain", domain, "--render", "--shm"},
                      Log("frames_server"));
  ASSERT_TRUE(server.WaitForLog("sail server: serving", 60.0)) << server.log();
  ASSERT_NE(server.log().find("same-host peers over shared memory"), std::string::npos)
      << server.log();
  for (const bool shm : {true, false}) {
    std::vector<std::string> argv = {SAIL_EXECUTABLE, "client", "--domain",     domain,
                                     "--camera",      "front",  "--duration-s", "1"};
    if (shm) argv.push_back("--shm");
    ChildProcess client(argv, Log(shm ? "frames_client_shm" : "frames_client_udp"));
    ASSERT_TRUE(client.Wait(120.0)) << client.log();
    ASSERT_EQ(client.exit_code(), 0) << client.log() << "\nserver:\n" << server.log();
    const std::string log = client.log();
    const size_t at = log.find("camera front: ");
    ASSERT_NE(at, std::string::npos) << log;
    // 1 s of sim time at 30 Hz.
    EXPECT_GE(std::atoi(log.c_str() + at + 14), 25) << log;
    EXPECT_NE(log.find(shm ? "read in place from shared memory (image_chunk)"
                           : "deserialised from the image topic"),
              std::string::npos)
        << log;
  }
}

// The sorted records of a lockstep evaluation with --shm, or without.
std::vector<std::string> Records(const std::string& out, bool shm) {
  fs::remove_all(out);
  // Two workers, two domains: the first on shared memory, the second on UDP.
  std::vector<std::string> argv = {SAIL_EXECUTABLE,
                                   "eval",
                                   "--tasks",
                                   "lift",
                                   "--methods",
                                   "dp",
                                   "--scenarios",
                                   "4",
                                   "--trials",
                                   "1",
                                   "--transport",
                                   "dds",
                                   "--workers",
                                   "2",
                                   "--no-video",
                                   "--out",
                                   out,
                                   "--domain",
                                   std::to_string(testing::ClaimTestDomain())};
  if (shm) argv.push_back("--shm");
  ChildProcess eval(argv, out + ".log");
  EXPECT_TRUE(eval.Wait(300.0)) << eval.log();
  EXPECT_EQ(eval.exit_code(), 0) << eval.log();
  std::ifstream in(out + "/results.jsonl");
  std::vector<std::string> lines;
  for (std::string line; std::getline(in, line);) lines.push_back(line);
  std::sort(lines.begin(), lines.end());
  return lines;
}

// Whether any server log under `out` says its peers were on shared memory.
bool ServedOnSharedMemory(const std::string& out) {
  for (const auto& f : fs::recursive_directory_iterator(out)) {
    if (f.path().filename().string().rfind("server_", 0) != 0) continue;
    std::ifstream in(f.path());
    const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    if (text.find("same-host peers over shared memory") != std::string::npos) return true;
  }
  return false;
}

TEST_F(SharedMemory, ALockstepEvaluationGivesTheSameRecordsAsOverUdp) {
  const std::string dir = "/tmp/sail_shm_test_eval_" + std::to_string(::getpid());
  const std::vector<std::string> udp = Records(dir + "_udp", false);
  const std::vector<std::string> shm = Records(dir + "_shm", true);
  ASSERT_EQ(udp.size(), 4u);
  EXPECT_EQ(shm, udp);
  EXPECT_TRUE(ServedOnSharedMemory(dir + "_shm")) << "the --shm run's server did not use it";
  EXPECT_FALSE(ServedOnSharedMemory(dir + "_udp"));
  for (const char* run : {"_udp", "_shm"}) {
    fs::remove_all(dir + run);
    fs::remove(dir + run + ".log");
  }
}

}  // namespace
}  // namespace sail
