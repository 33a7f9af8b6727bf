// A loopback-only DDS domain listens on the loopback device only: its
// wildcard-bound receive sockets are bound to `lo` (the kernel half of it,
// a datagram from another interface finding no socket, is
// tests/integration/loopback_only_netns.sh).
#include "sail/protocol/loopback_sockets.h"

#include <gtest/gtest.h>

#include <arpa/inet.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <fstream>
#include <sstream>

#include "../test_domain.h"
#include "sail/protocol/dds.h"

namespace sail::protocol {
namespace {

std::string Shipped(const std::string& name) {
  std::ifstream in(std::string(SAIL_TEST_DATA_DIR) + "/protocol/config/" + name);
  std::stringstream text;
  text << in.rdbuf();
  return text.str();
}

std::string Domain(const std::string& general) {
  return "<CycloneDDS><Domain Id=\"any\"><General>" + general + "</General></Domain></CycloneDDS>";
}

// A UDP socket bound to `address`, port chosen by the kernel.
int BoundUdpSocket(const char* address) {
  const int fd = ::socket(AF_INET, SOCK_DGRAM, 0);
  sockaddr_in a{};
  a.sin_family = AF_INET;
  ::inet_pton(AF_INET, address, &a.sin_addr);
  EXPECT_EQ(::bind(fd, reinterpret_cast<sockaddr*>(&a), sizeof a), 0);
  return fd;
}

// Every UDP socket of this process is on a loopback address or bound to
// the loopback device; the number of the latter.
int CheckAllOnLoopback() {
  int on_device = 0;
  for (const UdpSocketId& s : UdpSocketsOfThisProcess()) {
    sockaddr_storage a{};
    socklen_t len = sizeof a;
    EXPECT_EQ(::getsockname(s.fd, reinterpret_cast<sockaddr*>(&a), &len), 0);
    char text[INET6_ADDRSTRLEN] = "?";
    bool loopback_address = false;
    if (a.ss_family == AF_INET) {
      const auto& v4 = reinterpret_cast<const sockaddr_in&>(a);
      loopback_address = (ntohl(v4.sin_addr.s_addr) >> 24) == 127;
      ::inet_ntop(AF_INET, &v4.sin_addr, text, sizeof text);
    } else {
      const auto& v6 = reinterpret_cast<const sockaddr_in6&>(a);
      loopback_address = IN6_IS_ADDR_LOOPBACK(&v6.sin6_addr);
      ::inet_ntop(AF_INET6, &v6.sin6_addr, text, sizeof text);
    }
    const std::string device = BoundDevice(s.fd);
    EXPECT_TRUE(loopback_address || device == "lo")
        << "UDP socket fd " << s.fd << " on " << text << " bound to device '" << device << "'";
    if (device == "lo") ++on_device;
  }
  return on_device;
}

TEST(LoopbackSockets, TheShippedLoopbackConfigurationIsLoopbackOnlyAndTheNetworkOneIsNot) {
  EXPECT_TRUE(ConfigIsLoopbackOnly(Shipped("cyclonedds-loopback.xml")));
  EXPECT_FALSE(ConfigIsLoopbackOnly(Shipped("cyclonedds-network.xml")));
}

TEST(LoopbackSockets, AConfigurationIsLoopbackOnlyWhenEveryInterfaceItNamesIsLo) {
  EXPECT_TRUE(
      ConfigIsLoopbackOnly(Domain("<Interfaces><NetworkInterface name=\"lo\"/></Interfaces>")));
  EXPECT_TRUE(ConfigIsLoopbackOnly(
      Domain("<Interfaces><NetworkInterface name='lo' priority=\"default\"></NetworkInterface>"
             "<!-- <NetworkInterface name=\"eth0\"/> --></Interfaces>")));
  EXPECT_TRUE(ConfigIsLoopbackOnly(
      Domain("<Interfaces><NetworkInterface\n  name = \"lo\" /></Interfaces>")));
  // The attribute is read by its whole name, not as the end of another.
  EXPECT_FALSE(ConfigIsLoopbackOnly(
      Domain("<Interfaces><NetworkInterface multicast_name=\"lo\" name=\"eth0\"/></Interfaces>")));
  EXPECT_FALSE(
      ConfigIsLoopbackOnly(Domain("<Interfaces><NetworkInterface hostname=\"lo\"/></Interfaces>")));
  // Another interface beside lo, an interface by address or chosen by
  // Cyclone, or none named at all: not loopback-only.
  EXPECT_FALSE(
      ConfigIsLoopbackOnly(Domain("<Interfaces><NetworkInterface name=\"lo\"/><NetworkInterface "
                                  "name=\"eth0\"/></Interfaces>")));
  EXPECT_FALSE(ConfigIsLoopbackOnly(
      Domain("<Interfaces><NetworkInterface address=\"127.0.0.1\"/></Interfaces>")));
  EXPECT_FALSE(ConfigIsLoopbackOnly(
      Domain("<Interfaces><NetworkInterface autodetermine=\"true\"/></Interfaces>")));
  EXPECT_FALSE(
      ConfigIsLoopbackOnly(Domain("<NetworkInterfaceAddress>lo</NetworkInterfaceAddress>")));
  EXPECT_FALSE(ConfigIsLoopbackOnly(Domain("<AllowMulticast>false</AllowMulticast>")));
  // A section for one domain: which sections apply depends on the domain.
  EXPECT_FALSE(ConfigIsLoopbackOnly(
      "<CycloneDDS><Domain Id=\"any\"><General><Interfaces><NetworkInterface name=\"lo\"/>"
      "</Interfaces></General></Domain><Domain Id=\"3\"><General/></Domain></CycloneDDS>"));
  // Fragments are read together: a later one naming eth0 widens the domain.
  EXPECT_FALSE(ConfigIsLoopbackOnly(
      Domain("<Interfaces><NetworkInterface name=\"lo\"/></Interfaces>") + "," +
      Domain("<Interfaces><NetworkInterface name=\"eth0\"/></Interfaces>")));
}

int PortOf(int fd) {
  sockaddr_in a{};
  socklen_t len = sizeof a;
  EXPECT_EQ(::getsockname(fd, reinterpret_cast<sockaddr*>(&a), &len), 0);
  return ntohs(a.sin_port);
}

TEST(LoopbackSockets, OnlyNewWildcardSocketsOnTheDomainsPortsAreBoundToTheLoopbackDevice) {
  const int old_wildcard = BoundUdpSocket("0.0.0.0");
  const std::vector<UdpSocketId> before = UdpSocketsOfThisProcess();
  const int new_wildcard = BoundUdpSocket("0.0.0.0");
  const int new_loopback = BoundUdpSocket("127.0.0.1");
  const int other_port = BoundUdpSocket("0.0.0.0");
  const int port = PortOf(new_wildcard);
  ASSERT_NE(PortOf(other_port), port);
  EXPECT_EQ(BindNewUdpSocketsToLoopback(before, port, port), 1);
  EXPECT_EQ(BoundDevice(new_wildcard), "lo");
  EXPECT_EQ(BoundDevice(old_wildcard), "") << "a socket from before is not this domain's";
  EXPECT_EQ(BoundDevice(new_loopback), "") << "a loopback address needs no device";
  EXPECT_EQ(BoundDevice(other_port), "") << "a port outside the domain's is not its";
  EXPECT_EQ(BindNewUdpSocketsToLoopback(before, 1, 65535), 1) << "only the other port is left";
  EXPECT_EQ(BindNewUdpSocketsToLoopback(before, 1, 65535), 0) << "bound once";
  ::close(other_port);
  // Still reachable on loopback.
  sockaddr_in to{};
  socklen_t len = sizeof to;
  ASSERT_EQ(::getsockname(new_wildcard, reinterpret_cast<sockaddr*>(&to), &len), 0);
  ::inet_pton(AF_INET, "127.0.0.1", &to.sin_addr);
  const char sent[] = "rtps";
  ASSERT_EQ(
      ::sendto(new_loopback, sent, sizeof sent, 0, reinterpret_cast<sockaddr*>(&to), sizeof to),
      static_cast<ssize_t>(sizeof sent));
  char got[16] = {};
  timeval wait{2, 0};
  ::setsockopt(new_wildcard, SOL_SOCKET, SO_RCVTIMEO, &wait, sizeof wait);
  EXPECT_EQ(::recv(new_wildcard, got, sizeof got, 0), static_cast<ssize_t>(sizeof sent));
  for (const int fd : {old_wildcard, new_wildcard, new_loopback}) ::close(fd);
}

TEST(LoopbackSockets, AParticipantOnTheLoopbackConfigurationListensOnLoopbackOnly) {
  DdsConfig config;
  config.domain_id = testing::ClaimTestDomain();
  config.config_file = std::string(SAIL_TEST_DATA_DIR) + "/protocol/config/cyclonedds-loopback.xml";
  Participant a(config), b(config);
  EXPECT_GE(CheckAllOnLoopback(), 2) << "Cyclone's discovery and unicast receive sockets";
}

TEST(LoopbackSockets, AParticipantOnTheNetworkConfigurationKeepsItsWildcardSockets) {
  ::setenv("SAIL_DDS_INTERFACE", "lo", 1);
  DdsConfig config;
  config.domain_id = testing::ClaimTestDomain();
  config.config_file = std::string(SAIL_TEST_DATA_DIR) + "/protocol/config/cyclonedds-network.xml";
  const std::vector<UdpSocketId> before = UdpSocketsOfThisProcess();
  Participant p(config);
  int wildcard = 0;
  for (const UdpSocketId& s : UdpSocketsOfThisProcess()) {
    if (std::find(before.begin(), before.end(), s) != before.end()) continue;
    EXPECT_EQ(BoundDevice(s.fd), "") << "fd " << s.fd;
    sockaddr_in a{};
    socklen_t len = sizeof a;
    if (::getsockname(s.fd, reinterpret_cast<sockaddr*>(&a), &len) == 0 &&
        a.sin_family == AF_INET && a.sin_addr.s_addr == htonl(INADDR_ANY))
      ++wildcard;
  }
  EXPECT_GE(wildcard, 1) << "the network configuration's receive sockets stay on every address";
}

}  // namespace
}  // namespace sail::protocol
