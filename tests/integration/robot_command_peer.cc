// A would-be commander for robot_security_test in a process of its own
// (within one process Cyclone matches participants locally, without
// authenticating them): with the keys of `bundle` ("-": none), it publishes
// joint commands that drive joint 2 of `robot` with +40 N m, at 500 Hz for
// `seconds`. Every command is valid for a real-time world (tick 0, stamp 0,
// finite fields within the Panda's limits), so a server that accepts the
// writer moves the arm.
//
// With a last argument "stop" it publishes episode stop requests on the
// world's episode_control topic instead, at 50 Hz.
//
// Prints "publishing" once its writer exists, then "published N matched M"
// (M: the most subscriptions the writer ever matched). Exit code 0; 3 when
// DDS refuses the writer itself (no permission to publish the topic); 1 on
// any other error.
//
// usage: sail_robot_command_peer <domain> <dds config> <bundle|-> <world> <robot> <seconds> [stop]
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <memory>
#include <string>
#include <thread>

#include "sail/common/check.h"
#include "sail/protocol/dds.h"
#include "sail/protocol/topics.h"

namespace {

using Clock = std::chrono::steady_clock;

// Publishes `m` on `topic` every `period` until `until`, numbering each
// sample with `number`; the exit code (3: DDS refused the writer).
template <typename Msg>
int PublishUntil(const sail::protocol::Participant& p, const std::string& topic, Msg m,
                 void (*number)(Msg*, uint64_t), std::chrono::milliseconds period,
                 Clock::time_point until) {
  using namespace sail::protocol;
  std::unique_ptr<Publisher<Msg>> pub;
  try {
    pub = std::make_unique<Publisher<Msg>>(p, topic, Qos::kReliable);
  } catch (const sail::Error& e) {
    std::printf("writer refused: %s\n", e.what());
    return 3;
  }
  std::printf("publishing\n");
  std::fflush(stdout);
  uint64_t published = 0;
  int matched = 0;
  while (Clock::now() < until) {
    matched = std::max(matched, pub->matched());
    number(&m, ++published);
    pub->Publish(m);
    std::this_thread::sleep_for(period);
  }
  std::printf("published %llu matched %d\n", static_cast<unsigned long long>(published), matched);
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  using namespace sail::protocol;
  const bool stop = argc == 8 && std::string(argv[7]) == "stop";
  if (argc != 7 && !stop) {
    std::fprintf(stderr,
                 "usage: %s <domain> <dds config> <bundle|-> <world> <robot> <seconds> [stop]\n",
                 argv[0]);
    return 2;
  }
  try {
    DdsConfig c;
    c.domain_id = std::atoi(argv[1]);
    c.config_file = argv[2];
    if (std::string(argv[3]) != "-") c.security_dir = argv[3];
    const std::string world = argv[4], robot = argv[5];
    Participant p(c);
    const auto until = Clock::now() + std::chrono::duration_cast<Clock::duration>(
                                          std::chrono::duration<double>(std::atof(argv[6])));
    if (stop) {
      EpisodeControlMsg m;
      m.action = EpisodeAction::kStop;
      return PublishUntil<EpisodeControlMsg>(
          p, topics::EpisodeControl(world), m,
          [](EpisodeControlMsg* e, uint64_t n) { e->request_id = n; },
          std::chrono::milliseconds(20), until);
    }
    JointCommandMsg m;
    m.robot = robot;
    m.tick = 0;
    m.stamp_s = 0.0;
    m.tau_nm.assign(7, 0.0);
    m.tau_nm[1] = 40.0;
    m.gripper_width_m = 0.04;
    m.gripper_speed_m_s = 0.1;
    m.gripper_force_n = 20.0;
    return PublishUntil<JointCommandMsg>(
        p, topics::JointCommand(world, robot), m,
        [](JointCommandMsg* j, uint64_t n) { j->seq = n; }, std::chrono::milliseconds(2), until);
  } catch (const sail::Error& e) {
    std::fprintf(stderr, "%s\n", e.what());
    return 1;
  }
}
