// One-way latency of camera frames over DDS on loopback, between two
// processes: this program publishes frames (the send time, CLOCK_MONOTONIC,
// in the first bytes of the payload) and spawns itself as the subscriber,
// which prints the median and p99 of receive - send and the frames lost.
// The receive time is taken when the frame is in the subscriber's ImageMsg,
// as a client has it.
//
// usage: sail_bench_frame_latency [--shm] [--chunk] [width height rate_hz frames]
//   (default 640 480 30 300); --shm: both sides on DDS shared memory
//   (iceoryx; needs a running RouDi: scripts/shm.sh start); --chunk: the
//   frames as fixed-size image chunks (protocol::ImageChunkWire; in place in
//   shared memory with --shm) instead of the variable-size Image_.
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

template <typename Wire>
int Subscribe(int domain, int frames, bool shm) {
  sail::protocol::Participant p(Loopback(domain, shm));
  sail::protocol::Subscriber<sail::protocol::ImageMsg, Wire> sub(p, "rt/bench/cam/image",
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
      sub.zero_copy()       ? "shared memory, in place"
      : sub.shared_memory() ? "shared memory"
                            : "UDP",
      latency_us[latency_us.size() / 2], latency_us[latency_us.size() * 99 / 100],
      latency_us.back());
  return 0;
}

template <typename Wire>
int Publish(int w, int h, double rate, int frames, bool shm, bool chunk) {
  const int domain = sail::testing::TestDomain();
  sail::protocol::Participant p(Loopback(domain, shm));
  sail::protocol::Publisher<sail::protocol::ImageMsg, Wire> pub(p, "rt/bench/cam/image",
                                                                sail::protocol::Qos::kSensor);
  char self[4096] = {0};
  if (readlink("/proc/self/exe", self, sizeof self - 1) <= 0) return 2;
  std::vector<std::string> child_argv = {self, "--subscribe", std::to_string(domain),
                                         std::to_string(frames)};
  if (chunk) child_argv.insert(child_argv.begin() + 1, "--chunk");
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
  std::printf("%dx%d rgb8 at %.0f Hz%s: %s", w, h, rate, chunk ? " as image chunks" : "",
              child.log().c_str());
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  sail::TuneAllocator();
  bool shm = false, chunk = false;
  std::vector<std::string> args;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--shm")
      shm = true;
    else if (a == "--chunk")
      chunk = true;
    else
      args.push_back(a);
  }
  using sail::protocol::ImageChunkWire;
  using sail::protocol::ImageMsg;
  if (args.size() == 3 && args[0] == "--subscribe") {
    const int domain = std::atoi(args[1].c_str()), frames = std::atoi(args[2].c_str());
    return chunk ? Subscribe<ImageChunkWire>(domain, frames, shm)
                 : Subscribe<ImageMsg>(domain, frames, shm);
  }
  if (!args.empty() && args.size() != 4) {
    std::printf(
        "usage: %s [--shm] [--chunk] [width height rate_hz frames]   (default 640 480 30 300)\n"
        "  publishes rgb8 frames over DDS on loopback (--shm: iceoryx shared memory, with\n"
        "  a RouDi running: scripts/shm.sh start) to a subscriber process it starts,\n"
        "  which prints the one-way latency (median, p99) and the frames lost; --chunk\n"
        "  sends them as fixed-size image chunks (in place in shared memory with --shm)\n",
        argv[0]);
    return args.size() == 1 && (args[0] == "-h" || args[0] == "--help") ? 0 : 2;
  }
  const int w = args.empty() ? 640 : std::atoi(args[0].c_str());
  const int h = args.empty() ? 480 : std::atoi(args[1].c_str());
  const double rate = args.empty() ? 30.0 : std::atof(args[2].c_str());
  const int frames = args.empty() ? 300 : std::atoi(args[3].c_str());
  if (shm && !sail::protocol::RouDiRunning()) {
    std::fprintf(stderr, "--shm needs a running iceoryx RouDi: scripts/shm.sh start\n");
    return 2;
  }
  return chunk ? Publish<ImageChunkWire>(w, h, rate, frames, shm, chunk)
               : Publish<ImageMsg>(w, h, rate, frames, shm, chunk);
}
