#include "sail/common/latency.h"
#include "sail/common/latency_stats.h"

#include <gtest/gtest.h>

#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <set>

namespace sail {
namespace {

struct Stats {
  double mean = 0, sd = 0, drop_rate = 0;
};

Stats Measure(const LatencySpec& spec, uint64_t seed, int n) {
  LatencySampler s(spec, seed);
  double sum = 0, sum2 = 0;
  int kept = 0, dropped = 0;
  for (int i = 0; i < n; ++i) {
    const auto d = s.Next();
    if (d.dropped) {
      ++dropped;
      continue;
    }
    sum += d.delay_s;
    sum2 += d.delay_s * d.delay_s;
    ++kept;
  }
  Stats st;
  st.mean = sum / kept;
  st.sd = std::sqrt(std::max(0.0, sum2 / kept - st.mean * st.mean));
  st.drop_rate = static_cast<double>(dropped) / n;
  return st;
}

TEST(Latency, FixedPlusUniformJitterAndDropsMatchTheirDistribution) {
  const LatencySpec spec = ParseLatencySpec("fixed_s=0.03,uniform_s=0.01,drop=0.05", "state");
  const Stats st = Measure(spec, 1, 10000);
  EXPECT_NEAR(st.mean, 0.035, 0.0005);                 // 0.03 + 0.01 / 2
  EXPECT_NEAR(st.sd, 0.01 / std::sqrt(12.0), 0.0002);  // uniform spread
  EXPECT_NEAR(st.drop_rate, 0.05, 0.0066);             // ~3 sigma of a binomial
}

TEST(Latency, NormalJitterIsTruncatedAtZero) {
  LatencySpec spec;
  spec.jitter = LatencySpec::Jitter::kNormal;
  spec.jitter_s = 0.004;
  const Stats st = Measure(spec, 2, 10000);
  // max(0, sigma Z) for standard normal Z: half the draws are 0, the mean is
  // sigma / sqrt(2 pi).
  EXPECT_NEAR(st.mean, 0.004 / std::sqrt(2 * M_PI), 0.0001);
  LatencySampler s(spec, 2);
  for (int i = 0; i < 1000; ++i) EXPECT_GE(s.Next().delay_s, 0.0);
}

TEST(Latency, HistogramDrawsComeFromTheFile) {
  const std::string path =
      std::filesystem::temp_directory_path() / ("sail_hist_" + std::to_string(::getpid()));
  std::ofstream(path) << "# measured\n0.010\n0.020\n0.030 # slow\n\n";
  const LatencySpec spec = ParseLatencySpec("histogram=" + path, "camera front");
  ASSERT_EQ(spec.histogram_s.size(), 3u);
  LatencySampler s(spec, 3);
  int counts[3] = {0, 0, 0};
  for (int i = 0; i < 9000; ++i) {
    const double d = s.Next().delay_s;
    ASSERT_TRUE(d == 0.010 || d == 0.020 || d == 0.030) << d;
    ++counts[static_cast<int>(std::lround(d * 100)) - 1];
  }
  for (int c : counts) EXPECT_NEAR(c, 3000, 250);
  std::filesystem::remove(path);
}

// Found by fuzz/latency_histogram_fuzzer: a 120 s line was read without
// complaint, and only a spec built from it would have refused it.
TEST(Latency, AHistogramLineOutsideTheBoundIsRefusedWithItsLineNumber) {
  const std::string path =
      std::filesystem::temp_directory_path() / ("sail_hist_far_" + std::to_string(::getpid()));
  std::ofstream(path) << "# measured\n0.081\n120\n";
  try {
    LoadLatencyHistogram(path);
    ADD_FAILURE() << "accepted";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("line 3: 120 s is outside [0, 60] s"), std::string::npos)
        << e.what();
  }
  std::filesystem::remove(path);
}

// Found by fuzz/latency_config_fuzzer: a normal jitter of 50 s drew 80 s.
TEST(Latency, NoDrawExceedsTheLongestDelay) {
  LatencySpec spec;
  spec.fixed_s = 30.0;
  spec.jitter = LatencySpec::Jitter::kNormal;
  spec.jitter_s = 50.0;
  LatencySampler s(spec, 5);
  double longest = 0;
  for (int i = 0; i < 1000; ++i) longest = std::max(longest, s.Next().delay_s);
  EXPECT_EQ(longest, kMaxLatency_s) << "a third of the draws lie past 60 s before the bound";
}

TEST(Latency, BurstsDropRunsOfSamples) {
  LatencySpec spec;
  spec.burst_probability = 0.01;
  spec.burst_length = 5;
  LatencySampler s(spec, 4);
  int dropped = 0, run = 0, longest = 0;
  for (int i = 0; i < 10000; ++i) {
    if (s.Next().dropped) {
      ++dropped;
      longest = std::max(longest, ++run);
    } else {
      run = 0;
    }
  }
  EXPECT_GE(longest, 5);
  EXPECT_NEAR(dropped / 10000.0, 0.01 * 5 / (1 + 0.01 * 4), 0.02);
}

TEST(Latency, TheSameSeedGivesTheSameSequence) {
  const LatencySpec spec =
      ParseLatencySpec("fixed_s=0.01,normal_s=0.003,drop=0.1,burst=0.01:3", "command");
  LatencySampler a(spec, 9), b(spec, 9), c(spec, 10);
  bool differs = false;
  for (int i = 0; i < 1000; ++i) {
    const auto x = a.Next(), y = b.Next(), z = c.Next();
    EXPECT_EQ(x.dropped, y.dropped);
    EXPECT_EQ(x.delay_s, y.delay_s);
    differs = differs || x.delay_s != z.delay_s;
  }
  EXPECT_TRUE(differs);
}

TEST(Latency, BadSpecsAreNamed) {
  auto error = [](const std::string& text) {
    try {
      ParseLatencySpec(text, "state");
    } catch (const Error& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  EXPECT_NE(error("fixed_s=-0.01").find("stream 'state': fixed delay must be in [0, 60] s"),
            std::string::npos);
  EXPECT_NE(error("drop=1.5").find("drop probability must be in [0, 1]"), std::string::npos);
  EXPECT_NE(error("speed=3").find("unknown key 'speed'"), std::string::npos);
  EXPECT_NE(error("fixed_s=abc").find("'abc' is not a number"), std::string::npos);
  EXPECT_NE(error("burst=0.1").find("burst needs"), std::string::npos);
  // A length beyond int's range (found by fuzz/latency_config_fuzzer) or not whole.
  EXPECT_NE(error("burst=0.01:3e45").find("burst length must be a whole number"),
            std::string::npos);
  EXPECT_NE(error("burst=0.01:2.5").find("burst length must be a whole number"), std::string::npos);
  EXPECT_NE(error("burst=0.01:nan").find("burst length must be a whole number"), std::string::npos);
  EXPECT_NE(error("histogram=/nonexistent").find("cannot be read"), std::string::npos);
  // Out of range: a delay of 100 s (ms written as s) or infinite.
  EXPECT_NE(error("fixed_s=100").find("fixed delay must be in [0, 60] s"), std::string::npos);
  EXPECT_NE(error("fixed_s=inf").find("fixed delay must be in [0, 60] s"), std::string::npos);
  EXPECT_NE(error("uniform_s=1e9").find("jitter must be in [0, 60] s"), std::string::npos);
}

TEST(DelayLine, ReleasesItemsExactlyAfterTheirDelay) {
  DelayLine<int> line;
  const long long delay = DelayTicks(0.005, 0.001);
  EXPECT_EQ(delay, 5);
  std::vector<int> out;
  for (long long tick = 0; tick < 20; ++tick) {
    if (tick < 10) line.Push(tick + delay, static_cast<int>(tick));
    out.clear();
    line.PopDue(tick, &out);
    if (tick >= 5 && tick < 15) {
      ASSERT_EQ(out.size(), 1u) << tick;
      EXPECT_EQ(out[0], tick - 5);  // the item sent 5 ticks earlier
    } else {
      EXPECT_TRUE(out.empty()) << tick;
    }
  }
  // Jittered releases come out in release order.
  line.Push(30, 1);
  line.Push(25, 2);
  line.Push(30, 3);
  out.clear();
  line.PopDue(40, &out);
  EXPECT_EQ(out, (std::vector<int>{2, 1, 3}));
}

TEST(DelayedStream, WithoutLatencyEveryItemArrivesAtTheTickItIsSent) {
  DelayedStream<int> stream;  // never reset: no latency
  EXPECT_FALSE(stream.delays());
  for (int k = 0; k < 5; ++k) {
    EXPECT_TRUE(stream.Send(k, 10 * k));
    EXPECT_EQ(stream.Arrived(k), (std::vector<int>{10 * k}));
    EXPECT_TRUE(stream.Arrived(k).empty());  // taken once
  }
  stream.Reset(LatencySpec{}, 1, 0.001);
  EXPECT_FALSE(stream.delays());
  EXPECT_THROW(stream.Reset(LatencySpec{}, 1, 0.0), Error);
}

TEST(DelayedStream, ItemsArriveAfterTheirDrawnDelayAndDroppedOnesNever) {
  DelayedStream<long long> stream;
  stream.Reset(ParseLatencySpec("fixed_s=0.003,drop=0.3", "t"), 7, 0.001);
  EXPECT_TRUE(stream.delays());
  int sent = 0, dropped = 0, arrived = 0;
  for (long long k = 0; k < 1000; ++k) {
    ++sent;
    if (!stream.Send(k, k)) ++dropped;
    for (long long item : stream.Arrived(k)) {
      EXPECT_EQ(item, k - 3) << "sent at " << item << ", arrived at " << k;
      ++arrived;
    }
  }
  EXPECT_NEAR(dropped, 300, 60);
  EXPECT_EQ(arrived + dropped + static_cast<int>(stream.in_flight()), sent);
  EXPECT_LE(stream.in_flight(), 3u);  // at most the last three are still on their way
  // A new episode forgets them.
  stream.Reset(ParseLatencySpec("fixed_s=0.003", "t"), 7, 0.001);
  EXPECT_EQ(stream.in_flight(), 0u);
  EXPECT_TRUE(stream.Arrived(5000).empty());
}

TEST(DelayedStream, JitterCanDeliverALaterItemFirstAndTheSameSeedTheSameOrder) {
  const LatencySpec spec = ParseLatencySpec("uniform_s=0.02", "t");
  auto order = [&](uint64_t seed) {
    DelayedStream<int> stream;
    stream.Reset(spec, seed, 0.001);
    std::vector<int> out;
    for (int k = 0; k < 200; ++k) {
      stream.Send(k, k);
      for (int item : stream.Arrived(k)) out.push_back(item);
    }
    return out;
  };
  const std::vector<int> a = order(3);
  EXPECT_FALSE(std::is_sorted(a.begin(), a.end())) << "20 ms of jitter over 1 ms sends reorders";
  EXPECT_EQ(a, order(3));
  EXPECT_NE(a, order(4));
}

TEST(LatencyStreamSeed, EveryStreamOfAnEpisodeDrawsFromItsOwnSeed) {
  std::set<uint64_t> seeds;
  size_t n = 0;
  for (int i = 0; i < 256; ++i)
    for (LatencyStream s :
         {LatencyStream::kRobotState, LatencyStream::kRobotCommand, LatencyStream::kGripper}) {
      seeds.insert(LatencyStreamSeed(42, s, i));
      ++n;
    }
  for (int i = 0; i < 1000; ++i, ++n)
    seeds.insert(LatencyStreamSeed(42, LatencyStream::kCamera, i));
  EXPECT_EQ(seeds.size(), n);
  EXPECT_NE(LatencyStreamSeed(42, LatencyStream::kRobotState, 0),
            LatencyStreamSeed(43, LatencyStream::kRobotState, 0));
  EXPECT_THROW(LatencyStreamSeed(1, LatencyStream::kRobotCommand, 256), Error);
  EXPECT_THROW(LatencyStreamSeed(1, LatencyStream::kCamera, 1000), Error);
  EXPECT_THROW(LatencyStreamSeed(1, LatencyStream::kGripper, -1), Error);
}

TEST(LatencyStats, PercentilesOverTheNewestWindow) {
  LatencyStats st(100);
  EXPECT_EQ(st.Summary().samples, 0u);
  EXPECT_EQ(st.Summary().max_s, 0.0);
  for (int k = 1; k <= 100; ++k) st.Add(0.001 * k);  // 1 .. 100 ms
  st.AddDropped(3);
  LatencySummary s = st.Summary();
  EXPECT_EQ(s.samples, 100u);
  EXPECT_EQ(s.dropped, 3u);
  EXPECT_DOUBLE_EQ(s.median_s, 0.050);
  EXPECT_DOUBLE_EQ(s.p99_s, 0.099);
  EXPECT_DOUBLE_EQ(s.max_s, 0.100);
  // 100 newer samples of 5 ms replace the window; the count keeps growing.
  for (int k = 0; k < 100; ++k) st.Add(0.005);
  s = st.Summary();
  EXPECT_EQ(s.samples, 200u);
  EXPECT_DOUBLE_EQ(s.max_s, 0.005);
  // Over the design-value windows used by the server: the bounds hold.
  LatencySampler draw(ParseLatencySpec("fixed_s=0.02,uniform_s=0.01", "t"), 5);
  LatencyStats big;
  for (int k = 0; k < 5000; ++k) big.Add(draw.Next().delay_s);
  s = big.Summary();
  EXPECT_NEAR(s.median_s, 0.025, 0.001);
  EXPECT_GE(s.p99_s, 0.0295);
  EXPECT_LT(s.max_s, 0.030);
  st.Clear();
  EXPECT_EQ(st.Summary().samples, 0u);
  EXPECT_THROW(LatencyStats(0), Error);
}

TEST(LatencyStats, PlanningBoundCoversTheJitter) {
  EXPECT_DOUBLE_EQ(LatencyPlanningBound(ParseLatencySpec("fixed_s=0.1", "t")), 0.1);
  EXPECT_DOUBLE_EQ(LatencyPlanningBound(ParseLatencySpec("fixed_s=0.1,uniform_s=0.05", "t")), 0.15);
  EXPECT_DOUBLE_EQ(LatencyPlanningBound(ParseLatencySpec("normal_s=0.01", "t")), 0.03);
  LatencySpec h;
  h.jitter = LatencySpec::Jitter::kHistogram;
  h.histogram_s = {0.01, 0.04, 0.02};
  EXPECT_DOUBLE_EQ(LatencyPlanningBound(h), 0.04);
}

TEST(LatencyConfig, OneFileGivesEveryStream) {
  const auto dir =
      std::filesystem::temp_directory_path() / ("sail_latency_cfg_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  std::ofstream(dir / "measured.txt") << "0.01\n0.03\n";
  const std::string path = (dir / "lat.yaml").string();
  std::ofstream(path) << "state: \"fixed_s=0.01\"\n"
                         "command: \"fixed_s=0.002,drop=0.1\"\n"
                         "gripper: \"fixed_s=0.05\"\n"
                         "inference: \"fixed_s=0.1,histogram=measured.txt\"\n"
                         "cameras:\n  all: \"fixed_s=0.03\"\n  wrist: \"normal_s=0.002\"\n";
  const LatencyConfig c = LoadLatencyConfig(path);
  EXPECT_DOUBLE_EQ(c.state.fixed_s, 0.01);
  EXPECT_DOUBLE_EQ(c.command.drop_probability, 0.1);
  EXPECT_DOUBLE_EQ(c.gripper.fixed_s, 0.05);
  ASSERT_EQ(c.inference.histogram_s.size(), 2u);  // relative to the file
  EXPECT_DOUBLE_EQ(c.inference.histogram_s[1], 0.03);
  ASSERT_EQ(c.cameras.size(), 2u);
  EXPECT_DOUBLE_EQ(c.cameras.at("").fixed_s, 0.03);
  EXPECT_EQ(c.cameras.at("wrist").jitter, LatencySpec::Jitter::kNormal);
  auto error_of = [&](const std::string& text) -> std::string {
    std::ofstream(path, std::ios::trunc) << text;
    try {
      LoadLatencyConfig(path);
    } catch (const Error& e) {
      return e.what();
    }
    return "";
  };
  EXPECT_NE(error_of("states: \"fixed_s=0.01\"\n").find("unknown field 'states'"),
            std::string::npos);
  const std::string bad = error_of("state: \"fixed_s=0.01\"\ncommand: \"fixed_s=-1\"\n");
  EXPECT_NE(bad.find("line 2"), std::string::npos) << bad;
  EXPECT_NE(bad.find("stream 'command': fixed delay must be in [0, 60] s"), std::string::npos)
      << bad;
  EXPECT_NE(error_of("cameras: [1, 2]\n").find("cameras is a map"), std::string::npos);
  EXPECT_NE(error_of("state: {fixed_s: 1}\n").find("needs a SPEC string"), std::string::npos);
  // A camera named by a map instead of a word (found by fuzz/latency_config_fuzzer).
  EXPECT_NE(error_of("cameras:\n  ? {front: 1}\n  : \"fixed_s=0.01\"\n")
                .find("a name in 'cameras' must be a plain word"),
            std::string::npos);
  EXPECT_NE(error_of("cameras:\n  front: \"fixed_s=0.01\"\n  front: \"fixed_s=0.02\"\n")
                .find("camera 'front' is given twice"),
            std::string::npos);
  std::filesystem::remove_all(dir);
  // The shipped example loads.
  const LatencyConfig shipped =
      LoadLatencyConfig(std::string(SAIL_TEST_DATA_DIR) + "/experiments/latency/rehearsal.yaml");
  EXPECT_GT(shipped.inference.fixed_s, 0.0);
  EXPECT_EQ(shipped.cameras.count("wrist"), 1u);
}

}  // namespace
}  // namespace sail
