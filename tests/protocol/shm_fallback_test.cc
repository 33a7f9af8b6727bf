// DDS without a RouDi: a participant that asks for shared memory gets UDP,
// is told once, and works. Its own test binary, never run beside the
// shared-memory test (RESOURCE_LOCK iceoryx), whose RouDi would otherwise
// come and go under it.
#include <gtest/gtest.h>

#include <chrono>
#include <string>
#include <vector>

#include "../test_domain.h"
#include "sail/common/check.h"
#include "sail/protocol/dds.h"
#include "sail/protocol/shared_memory.h"

namespace sail::protocol {
namespace {

DdsConfig TestDomain() {
  DdsConfig c;
  c.domain_id = testing::ClaimTestDomain();
  c.config_file = std::string(SAIL_TEST_DATA_DIR) + "/protocol/config/cyclonedds-loopback.xml";
  return c;
}

// Without a RouDi, a participant that asks for shared memory gets UDP, is
// told once, and works; a participant of the same domain that asks
// otherwise is refused.
TEST(SharedMemoryFallback, WithoutARouDiItIsUdpSaidOnceAndADomainKeepsOneSetting) {
  if (RouDiRunning()) GTEST_SKIP() << "an iceoryx RouDi serves this host";
  DdsConfig shm = TestDomain();
  shm.shared_memory = true;
  ::testing::internal::CaptureStderr();
  const auto start = std::chrono::steady_clock::now();
  Participant a(shm), b(shm);
  DdsConfig other = TestDomain();  // the second domain of the pair
  other.domain_id += 1;
  other.shared_memory = true;
  Participant c(other);
  const std::string said = ::testing::internal::GetCapturedStderr();
  EXPECT_LT(std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count(), 5.0);
  EXPECT_FALSE(a.shared_memory());
  EXPECT_FALSE(c.shared_memory());
  const std::string why = "no iceoryx RouDi runs on this host";
  EXPECT_NE(said.find(why), std::string::npos) << said;
  EXPECT_EQ(said.find(why), said.rfind(why)) << "said more than once:\n" << said;
  Subscriber<ClockMsg> sub(b, "rt/w/clock", Qos::kReliable);
  Publisher<ClockMsg> pub(a, "rt/w/clock", Qos::kReliable);
  EXPECT_FALSE(pub.shared_memory());
  std::vector<ClockMsg> got;
  ClockMsg m;
  m.tick = 7;
  for (int i = 0; i < 50 && got.empty(); ++i) {
    pub.Publish(m);
    sub.Wait(0.1);
    sub.Take(&got);
  }
  ASSERT_FALSE(got.empty());
  EXPECT_EQ(got.back().tick, 7);
  DdsConfig udp = TestDomain();
  try {
    Participant d(udp);
    ADD_FAILURE() << "a participant without shared memory joined a domain made with it";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("was made with shared memory"), std::string::npos)
        << e.what();
  }
}

}  // namespace
}  // namespace sail::protocol
