// A peer for dds_security_test in a process of its own (within one process
// Cyclone matches participants locally, without authenticating them):
// publishes a clock sample with tick 7 on the test topic every 50 ms for
// `seconds`, with the keys of `bundle` ("-": none).
//
// usage: sail_dds_security_peer <domain> <dds config> <bundle|-> <seconds>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <thread>

#include "sail/common/check.h"
#include "sail/protocol/dds.h"

int main(int argc, char** argv) {
  if (argc != 5) {
    std::fprintf(stderr, "usage: %s <domain> <dds config> <bundle|-> <seconds>\n", argv[0]);
    return 2;
  }
  try {
    sail::protocol::DdsConfig c;
    c.domain_id = std::atoi(argv[1]);
    c.config_file = argv[2];
    if (std::string(argv[3]) != "-") c.security_dir = argv[3];
    sail::protocol::Participant p(c);
    sail::protocol::Publisher<sail::protocol::ClockMsg> pub(p, "rt/sail_test/secured_clock",
                                                            sail::protocol::Qos::kReliable);
    sail::protocol::ClockMsg m;
    m.world = "w";
    m.tick = 7;
    std::printf("publishing\n");
    std::fflush(stdout);
    const auto until =
        std::chrono::steady_clock::now() + std::chrono::duration<double>(std::atof(argv[4]));
    int matched = 0;
    while (std::chrono::steady_clock::now() < until) {
      matched = std::max(matched, pub.matched());
      if (pub.matched() > 0) pub.Publish(m);
      std::this_thread::sleep_for(std::chrono::milliseconds(50));
    }
    std::printf("matched %d\n", matched);
    return 0;
  } catch (const sail::Error& e) {
    std::fprintf(stderr, "%s\n", e.what());
    return 1;
  }
}
