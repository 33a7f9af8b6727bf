// A gtest fixture that runs `sail server` as a child process on a DDS domain
// of its own, and a participant for the test's clients.
#pragma once

#include <gtest/gtest.h>

#include <functional>
#include <iostream>
#include <memory>

#include "process.h"
#include "sail/client/dds_robot.h"

namespace sail::testing {

class ServerProcessTest : public ::testing::Test {
 protected:
  // The fixture's command timeout. A test client shares two cores with
  // another test (an EGL render, a sanitizer build) and can stall for a few
  // hundred milliseconds of wall time between two commands; 0.3 s held the
  // robot of a healthy lockstep client under that load. Tests of the watchdog
  // itself pass a shorter one.
  static constexpr double kCommandTimeout_s = 1.5;

  // Starts the server (franka_table unless `extra` names worlds) with
  // `command_timeout_s`, and waits until it serves (a previous one of this
  // test is stopped first).
  void StartServer(const std::vector<std::string>& extra = {},
                   double command_timeout_s = kCommandTimeout_s) {
    std::vector<std::string> argv = {SAIL_EXECUTABLE, "server", "--domain",
                                     std::to_string(domain_.domain_id)};
    if (command_timeout_s >= 0) {  // < 0: the server's default for its clock
      argv.push_back("--command-timeout-s");
      argv.push_back(std::to_string(command_timeout_s));
    }
    argv.insert(argv.end(), extra.begin(), extra.end());
    server_.reset();  // a previous server of this test ends first
    server_ = std::make_unique<ChildProcess>(argv, log_);
    ASSERT_TRUE(server_->started());
    // Serving before the test's clients look for it: a loaded machine or
    // the sanitizers can make the start slow, a server that refused its
    // arguments ends at once.
    ASSERT_TRUE(server_->WaitForLog("sail server: serving", kServerStart_s) || !server_->running())
        << "the server did not start serving within " << kServerStart_s << " s:\n"
        << server_->log();
    participant_ = std::make_unique<protocol::Participant>(domain_);
  }
  void TearDown() override {
    if (server_ && ::testing::Test::HasFailure()) std::cerr << "server log:\n" << server_->log();
  }

  // The newest status satisfying `ok`, waiting up to timeout_s.
  protocol::EpisodeStatusMsg WaitForStatus(
      client::EpisodeClient* episode,
      const std::function<bool(const protocol::EpisodeStatusMsg&)>& ok, double timeout_s) {
    protocol::EpisodeStatusMsg s;
    const auto start = std::chrono::steady_clock::now();
    while (std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count() <
           timeout_s) {
      if (episode->Latest(&s, 0.1) && ok(s)) return s;
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
    return s;
  }

  static constexpr double kServerStart_s = 120.0;
  // A client: blocks on the waitset at once (spin_wait_s 0).
  protocol::DdsConfig domain_ = [] {
    protocol::DdsConfig d;
    d.domain_id = TestDomain();
    d.config_file = std::string(SAIL_TEST_DATA_DIR) + "/protocol/config/cyclonedds-loopback.xml";
    return d;
  }();
  std::string log_ = "/tmp/sail_server_test_" + std::to_string(::getpid()) + ".log";
  std::unique_ptr<ChildProcess> server_;
  std::unique_ptr<protocol::Participant> participant_;
};

}  // namespace sail::testing
