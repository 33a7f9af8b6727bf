// One-way latency of camera frames over DDS on loopback, between two
// processes: this program publishes frames (the send time, CLOCK_MONOTONIC,
// in the first bytes of the payload) and spawns itself as the subscriber,
// which prints the median and p99 of receive - send and the frames lost.
//
// usage: sail_bench_frame_latency [--shm] [width height rate_hz frames]
//   (default 640 480 30 300); --shm: both sides on DDS shared memory
//   (iceoryx; needs a running RouDi: scripts/shm.sh start).
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include "../tests/integration/process.h"
#include "sail/common/process.h"
#include "sail/protocol/dds.h"
#include "sail/protocol/shared_memory.h"

namespace {

int64_t NowNs() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(
             std::chrono::steady_clock::now().time_since_epoch())
      .count();
}

// The shipped loopback configuration on `domain`, on shared memory or not.
sail::protocol::DdsConfig Loopback(int domain, bool shm) {
  sail::protocol::DdsConfig dds;
  dds.domain_id = domain;
  dds.config_file = std::string(SAIL_BENCH_DATA_DIR) + "/protocol/config/cyclonedds-loopback.xml";
  dds.shared_memory = shm;
  return dds;
}

int Subscribe(int domain, int frames, bool shm) {
  sail::protocol::Participant p(Loopback(domain, shm));
  sail::protocol::Subscriber<sail::protocol::ImageMsg> sub(p, "rt/bench/cam/image",
                                                           sail::protocol::Qos::kSensor);
  std::vector<sail::protocol::ImageMsg> got;
  std::vector<double> latency_us;
  uint64_t first = 0, last = 0;
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(60);
  while (std::chrono::steady_clock::now() < deadline) {
    if (!sub.Wait(2.0)) break;
    got.clear();
    sub.Take(&got);
    const int64_t now = NowNs();
    for (const auto& m : got) {
      int64_t sent = 0;
      std::memcpy(&sent, m.data.data(), sizeof sent);
      latency_us.push_back(1e-3 * static_cast<double>(now - sent));
      if (first == 0) first = m.seq;
      last = m.seq;
    }
    if (last >= static_cast<uint64_t>(frames)) break;
  }
  if (latency_us.empty()) {
    std::printf("no frames received\n");
    return 1;
  }
  std::sort(latency_us.begin(), latency_us.end());
  const uint64_t expected = last - first + 1;
  std::printf(
      "frames received %zu of %llu (lost %llu) over %s; one-way latency median %.0f us, p99 %.0f "
      "us, max %.0f us\n",
      latency_us.size(), static_cast<unsigned long long>(expected),
      static_cast<unsigned long long>(expected - latency_us.size()),
      sub.shared_memory() ? "shared memory" : "UDP", latency_us[latency_us.size() / 2],
      latency_us[latency_us.size() * 99 / 100], latency_us.back());
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  sail::TuneAllocator();
  const bool shm = argc > 1 && std::string(argv[1]) == "--shm";
  if (shm) {
    --argc;
    ++argv;
  }
  if (argc == 4 && std::string(argv[1]) == "--subscribe")
    return Subscribe(std::atoi(argv[2]), std::atoi(argv[3]), shm);
  if (argc != 1 && argc != 5) {
    std::printf(
        "usage: %s [--shm] [width height rate_hz frames]   (default 640 480 30 300)\n"
        "  publishes rgb8 frames over DDS on loopback (--shm: iceoryx shared memory, with\n"
        "  a RouDi running: scripts/shm.sh start) to a subscriber process it starts,\n"
        "  which prints the one-way latency (median, p99) and the frames lost\n",
        argv[0]);
    return argc == 2 && (std::string(argv[1]) == "-h" || std::string(argv[1]) == "--help") ? 0 : 2;
  }
  const int w = argc > 4 ? std::atoi(argv[1]) : 640, h = argc > 4 ? std::atoi(argv[2]) : 480;
  const double rate = argc > 4 ? std::atof(argv[3]) : 30.0;
  const int frames = argc > 4 ? std::atoi(argv[4]) : 300;
  const int domain = sail::testing::TestDomain();
  if (shm && !sail::protocol::RouDiRunning()) {
    std::fprintf(stderr, "--shm needs a running iceoryx RouDi: scripts/shm.sh start\n");
    return 2;
  }
  sail::protocol::Participant p(Loopback(domain, shm));
  sail::protocol::Publisher<sail::protocol::ImageMsg> pub(p, "rt/bench/cam/image",
                                                          sail::protocol::Qos::kSensor);
  char self[4096] = {0};
  if (readlink("/proc/self/exe", self, sizeof self - 1) <= 0) return 2;
  std::vector<std::string> child_argv = {self, "--subscribe", std::to_string(domain),
                                         std::to_string(frames)};
  if (shm) child_argv.insert(child_argv.begin() + 1, "--shm");
  sail::testing::ChildProcess child(child_argv, "/tmp/sail_frame_latency.log");
  while (pub.matched() == 0) std::this_thread::sleep_for(std::chrono::milliseconds(10));
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  sail::protocol::ImageMsg m;
  m.camera = "cam";
  m.width = static_cast<uint32_t>(w);
  m.height = static_cast<uint32_t>(h);
  m.data.assign(static_cast<size_t>(w) * static_cast<size_t>(h) * 3, 128);
  auto next = std::chrono::steady_clock::now();
  for (int i = 1; i <= frames; ++i) {
    m.seq = static_cast<uint64_t>(i);
    const int64_t sent = NowNs();
    std::memcpy(m.data.data(), &sent, sizeof sent);
    pub.Publish(m);
    next += std::chrono::duration_cast<std::chrono::steady_clock::duration>(
        std::chrono::duration<double>(1.0 / rate));
    std::this_thread::sleep_until(next);
  }
  child.Wait(30.0);
  std::printf("%dx%d rgb8 at %.0f Hz: %s", w, h, rate, child.log().c_str());
  return 0;
}
