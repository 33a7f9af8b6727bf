// DDS Security on a domain: members of one fleet (identities and permissions
// signed by its CA, scripts/make-eval-keys.sh) exchange samples; a member of
// another fleet and a participant without keys are never matched and hear
// nothing; missing or mismatched key files are a clear error at creation.
// The publishing peer runs in a process of its own: within one process
// Cyclone matches participants locally, without authenticating them.
#include <gtest/gtest.h>

#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <string>
#include <thread>

#include "../test_domain.h"
#include "sail/common/check.h"
#include "sail/common/child_process.h"
#include "sail/protocol/dds.h"

namespace sail::protocol {
namespace {

namespace fs = std::filesystem;

// Two fleets, made once per test process: "alice" and "bob" share a CA,
// "mallory" has a CA of her own.
class DdsSecurity : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    root_ = fs::temp_directory_path() / ("sail_dds_security_" + std::to_string(::getpid()));
    fs::remove_all(root_);
    const std::string script = std::string(SAIL_TEST_DATA_DIR) + "/scripts/make-eval-keys.sh";
    const std::string quiet = " >/dev/null";
    ASSERT_EQ(
        std::system((script + " " + (root_ / "fleet").string() + " alice bob" + quiet).c_str()), 0);
    ASSERT_EQ(std::system((script + " " + (root_ / "other").string() + " mallory" + quiet).c_str()),
              0);
  }
  static void TearDownTestSuite() { fs::remove_all(root_); }

  static DdsConfig Config(const std::string& bundle) {
    DdsConfig c;
    c.domain_id = testing::ClaimTestDomain();
    c.config_file = std::string(SAIL_TEST_DATA_DIR) + "/protocol/config/cyclonedds-loopback.xml";
    if (!bundle.empty()) c.security_dir = (root_ / bundle).string();
    return c;
  }

  // Whether a publisher with the keys `from` (another process) reaches a
  // subscriber here with the keys `to` within `wait_s` ("" = no keys).
  static bool Reaches(const std::string& from, const std::string& to, double wait_s) {
    const DdsConfig here = Config(to);
    const std::string bundle = from.empty() ? "-" : (root_ / from).string();
    ChildProcess peer({SAIL_DDS_SECURITY_PEER, std::to_string(here.domain_id), here.config_file,
                       bundle, std::to_string(wait_s + 1.0)},
                      (root_ / "peer.log").string());
    EXPECT_TRUE(peer.WaitForLog("publishing", 10.0)) << peer.log();
    Participant b(here);
    Subscriber<ClockMsg> sub(b, "rt/sail_test/secured_clock", Qos::kReliable);
    std::vector<ClockMsg> got;
    const auto until = std::chrono::steady_clock::now() + std::chrono::duration<double>(wait_s);
    while (got.empty() && std::chrono::steady_clock::now() < until) {
      sub.Wait(0.05);
      sub.Take(&got);
    }
    return !got.empty() && got.back().tick == 7;
  }

  // A bundle `name` with the identity files of `identity` and the access
  // files of `access` (none when empty).
  static void MixBundle(const std::string& name, const std::string& identity,
                        const std::string& access) {
    const fs::path dir = root_ / name;
    fs::create_directories(dir);
    auto copy = [&](const std::string& from, std::initializer_list<const char*> files) {
      for (const char* f : files)
        fs::copy_file(root_ / from / f, dir / f, fs::copy_options::overwrite_existing);
    };
    copy(identity, {"identity_ca.pem", "identity.pem", "identity_key.pem"});
    if (!access.empty()) copy(access, {"permissions_ca.pem", "governance.p7s", "permissions.p7s"});
  }

  static fs::path root_;
};
fs::path DdsSecurity::root_;

TEST_F(DdsSecurity, MembersOfOneFleetTalk) {
  EXPECT_TRUE(Reaches("fleet/alice", "fleet/bob", 20.0));
}

TEST_F(DdsSecurity, AnotherFleetsMemberIsNeverHeard) {
  EXPECT_FALSE(Reaches("other/mallory", "fleet/bob", 3.0));
  EXPECT_FALSE(Reaches("fleet/alice", "other/mallory", 3.0));
}

TEST_F(DdsSecurity, AParticipantWithoutKeysIsNeverHeard) {
  EXPECT_FALSE(Reaches("", "fleet/bob", 3.0));
  EXPECT_FALSE(Reaches("fleet/alice", "", 3.0));
}

TEST_F(DdsSecurity, MissingOrForeignKeysAreAClearError) {
  // A file missing from the bundle is named.
  MixBundle("partial", "fleet/alice", "");
  try {
    Participant p(Config("partial"));
    FAIL() << "a bundle without permissions was accepted";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("permissions_ca.pem' is missing"), std::string::npos)
        << e.what();
  }
  // Alice's identity with Mallory's permissions (another CA): rejected.
  MixBundle("mixed", "fleet/alice", "other/mallory");
  try {
    Participant p(Config("mixed"));
    FAIL() << "permissions for another subject were accepted";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("are rejected"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace sail::protocol
