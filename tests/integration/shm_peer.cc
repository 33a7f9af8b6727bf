// A peer process for the shared-memory test (the contract's sensor QoS,
// best effort, keep last 1, as states and frames travel): `echo` sends back every robot
// state and camera frame it receives, frames both as Image_ and as
// fixed-size image chunks (on the *_back topics); `probe` sends them one at
// a time, waits for each to come back and checks that it is byte for byte
// what it sent. Both say whether each of their readers and writers is on
// shared memory, and whether the chunks' are in place (zero copy). Exit 0
// when every sample came back unchanged.
//
// usage: sail_shm_peer echo|probe <domain> <count>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <set>
#include <string>
#include <vector>

#include "sail/protocol/dds.h"

namespace {

using sail::protocol::ImageChunkWire;
using sail::protocol::ImageMsg;
using sail::protocol::Publisher;
using sail::protocol::Qos;
using sail::protocol::RobotStateMsg;
using sail::protocol::Subscriber;

const char* kState = "rt/shm_test/panda/state";
const char* kImage = "rt/shm_test/front/image";
const char* kChunk = "rt/shm_test/front/image_chunk";

const char* YesNo(bool b) { return b ? "yes" : "no"; }

int Echo(const sail::protocol::Participant& p, int count) {
  Subscriber<RobotStateMsg> states(p, kState, Qos::kSensor);
  Subscriber<ImageMsg> images(p, kImage, Qos::kSensor);
  Publisher<RobotStateMsg> states_back(p, std::string(kState) + "_back", Qos::kSensor);
  Publisher<ImageMsg> images_back(p, std::string(kImage) + "_back", Qos::kSensor);
  Subscriber<ImageMsg, ImageChunkWire> chunks(p, kChunk, Qos::kSensor);
  Publisher<ImageMsg, ImageChunkWire> chunks_back(p, std::string(kChunk) + "_back", Qos::kSensor);
  sail::protocol::WaitSet wait(p);
  wait.Attach(states);
  wait.Attach(images);
  wait.Attach(chunks);
  // Every distinct tick of each is echoed, resends too (the probe resends
  // until its echo comes); done when all came and nothing more for 2 s.
  std::set<int64_t> state_ticks, image_ticks, chunk_ticks;
  std::vector<RobotStateMsg> s;
  std::vector<ImageMsg> i, c;
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(60);
  auto last = std::chrono::steady_clock::now();
  while (std::chrono::steady_clock::now() < deadline) {
    const bool all = static_cast<int>(state_ticks.size()) >= count &&
                     static_cast<int>(image_ticks.size()) >= count &&
                     static_cast<int>(chunk_ticks.size()) >= count;
    if (all && std::chrono::steady_clock::now() - last > std::chrono::seconds(2)) break;
    wait.Wait(0.1);
    s.clear();
    i.clear();
    c.clear();
    states.Take(&s);
    images.Take(&i);
    chunks.Take(&c);
    for (const auto& m : s) states_back.Publish(m), state_ticks.insert(m.tick);
    for (const auto& m : i) images_back.Publish(m), image_ticks.insert(m.tick);
    for (const auto& m : c) chunks_back.Publish(m), chunk_ticks.insert(m.tick);
    if (!s.empty() || !i.empty() || !c.empty()) last = std::chrono::steady_clock::now();
  }
  const int echoed_states = static_cast<int>(state_ticks.size());
  const int echoed_images = static_cast<int>(image_ticks.size());
  const int echoed_chunks = static_cast<int>(chunk_ticks.size());
  std::printf(
      "echo: %d states, %d frames, %d chunks; shared memory: readers %s %s %s, writers %s %s "
      "%s; chunks in place: reader %s, writer %s\n",
      echoed_states, echoed_images, echoed_chunks, YesNo(states.shared_memory()),
      YesNo(images.shared_memory()), YesNo(chunks.shared_memory()),
      YesNo(states_back.shared_memory()), YesNo(images_back.shared_memory()),
      YesNo(chunks_back.shared_memory()), YesNo(chunks.zero_copy()),
      YesNo(chunks_back.zero_copy()));
  return echoed_states >= count && echoed_images >= count && echoed_chunks >= count ? 0 : 1;
}

// Sends `sent` until its echo comes back (a sample sent before the echo's
// reader matched is lost), then checks the echo.
template <typename Msg, typename Wire>
bool RoundTrip(Publisher<Msg, Wire>* out, Subscriber<Msg, Wire>* back, const Msg& sent) {
  const std::vector<uint8_t> want = sail::protocol::SerializeSample(sent);
  std::vector<Msg> got;
  for (int attempt = 0; attempt < 100; ++attempt) {
    out->Publish(sent);
    for (int w = 0; w < 10; ++w) {
      back->Wait(0.01);
      got.clear();
      back->Take(&got);
      for (const Msg& m : got)
        if (m.tick == sent.tick) return sail::protocol::SerializeSample(m) == want;
    }
  }
  return false;
}

int Probe(const sail::protocol::Participant& p, int count) {
  Publisher<RobotStateMsg> states(p, kState, Qos::kSensor);
  Publisher<ImageMsg> images(p, kImage, Qos::kSensor);
  Subscriber<RobotStateMsg> states_back(p, std::string(kState) + "_back", Qos::kSensor);
  Subscriber<ImageMsg> images_back(p, std::string(kImage) + "_back", Qos::kSensor);
  Publisher<ImageMsg, ImageChunkWire> chunks(p, kChunk, Qos::kSensor);
  Subscriber<ImageMsg, ImageChunkWire> chunks_back(p, std::string(kChunk) + "_back", Qos::kSensor);
  int equal_states = 0, equal_images = 0, equal_chunks = 0;
  for (int k = 1; k <= count; ++k) {
    RobotStateMsg s;
    s.robot = "panda";
    s.episode = 3;
    s.tick = 2 * k;
    s.stamp_s = 0.002 * k;
    s.q_rad = {0.1 * k, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785};
    s.qd_rad_s.assign(7, 0.01 * k);
    s.tau_nm.assign(7, -1.5);
    s.ee_position_m = {0.4, 0.0, 0.3 + 0.001 * k};
    s.gripper_width_m = 0.08;
    equal_states += RoundTrip(&states, &states_back, s);
    ImageMsg f;
    f.camera = "front";
    f.episode = 3;
    f.tick = 2 * k;
    f.stamp_s = s.stamp_s;
    f.seq = static_cast<uint64_t>(k);
    f.width = 640;
    f.height = 480;
    f.encoding = "rgb8";
    f.data.resize(640u * 480u * 3u);
    for (size_t b = 0; b < f.data.size(); ++b) f.data[b] = static_cast<uint8_t>(b * 7 + k);
    equal_images += RoundTrip(&images, &images_back, f);
    // A smaller frame in the same chunk: only its bytes come back.
    f.width = 128;
    f.height = 96;
    f.data.resize(128u * 96u * 3u);
    equal_chunks += RoundTrip(&chunks, &chunks_back, f);
  }
  std::printf(
      "probe: %d of %d states, %d of %d frames and %d of %d chunks came back unchanged; shared "
      "memory: writers %s %s %s, readers %s %s %s; chunks in place: writer %s, reader %s\n",
      equal_states, count, equal_images, count, equal_chunks, count, YesNo(states.shared_memory()),
      YesNo(images.shared_memory()), YesNo(chunks.shared_memory()),
      YesNo(states_back.shared_memory()), YesNo(images_back.shared_memory()),
      YesNo(chunks_back.shared_memory()), YesNo(chunks.zero_copy()),
      YesNo(chunks_back.zero_copy()));
  return equal_states == count && equal_images == count && equal_chunks == count ? 0 : 1;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 4) {
    std::fprintf(stderr, "usage: sail_shm_peer echo|probe <domain> <count>\n");
    return 2;
  }
  std::setvbuf(stdout, nullptr, _IOLBF, 0);  // each line reaches the log as it is said
  sail::protocol::DdsConfig dds;
  dds.domain_id = std::atoi(argv[2]);
  dds.config_file = std::string(SAIL_TEST_DATA_DIR) + "/protocol/config/cyclonedds-loopback.xml";
  dds.shared_memory = true;
  const sail::protocol::Participant p(dds);
  std::printf("%s: domain on shared memory: %s\n", argv[1], YesNo(p.shared_memory()));
  const std::string mode = argv[1];
  const int count = std::atoi(argv[3]);
  if (mode == "echo") return Echo(p, count);
  if (mode == "probe") return Probe(p, count);
  return 2;
}
