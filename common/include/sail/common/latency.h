// Latency models for injected delays (sim time): a fixed delay plus a jitter
// distribution, random drops and burst drops, all drawn from a seed, and a
// delay line that releases timestamped items at send time + delay. Used by
// the server for its streams and by the client for inference delay.
#pragma once

#include <cstdint>
#include <deque>
#include <iterator>
#include <map>
#include <optional>
#include <random>
#include <string>
#include <vector>

#include "sail/common/check.h"

namespace sail {

struct LatencySpec {
  enum class Jitter { kNone, kUniform, kNormal, kHistogram };
  double fixed_s = 0.0;  // always added
  Jitter jitter = Jitter::kNone;
  double jitter_s = 0.0;            // uniform: [0, jitter_s); normal: sigma (truncated at zero)
  std::vector<double> histogram_s;  // empirical: each draw picks one of these (seconds)
  double drop_probability = 0.0;    // each sample independently
  double burst_probability = 0.0;   // chance that a burst of drops starts at a sample
  int burst_length = 0;             // samples dropped in a burst

  bool is_zero() const {
    return fixed_s == 0 && jitter == Jitter::kNone && drop_probability == 0 &&
           burst_probability == 0;
  }
};

// The longest delay any stream models, s: a delay longer than a minute is a
// unit mistake (ms written as s), and would hold every sample of an episode
// in the delay line. Specs, histograms and every draw stay within [0, it].
constexpr double kMaxLatency_s = 60.0;

// Throws sail::Error for delays outside [0, kMaxLatency_s], negative delays, probabilities outside
// [0, 1], a burst probability without a positive length, or an empty histogram.
void ValidateLatencySpec(const LatencySpec& spec, const std::string& stream);

// Parses "fixed_s=0.03,uniform_s=0.01,drop=0.02,burst=0.001:5" (keys: fixed_s,
// uniform_s, normal_s, histogram=<file>, drop, burst=<probability>:<length>),
// as given on a command line. Throws sail::Error naming the stream and key.
// A relative histogram file is taken from `base_dir` when one is given.
LatencySpec ParseLatencySpec(const std::string& text, const std::string& stream,
                             const std::string& base_dir = "");

// The latency of every stream of an experiment, as one file gives it
// (docs/dds.md): robot state, command torques, gripper command, camera
// frames (by camera name; "" for every other camera) and the client's
// inference delay.
struct LatencyConfig {
  LatencySpec state, command, gripper, inference;
  std::map<std::string, LatencySpec> cameras;
};

// A YAML map of stream -> SPEC string (ParseLatencySpec syntax), `cameras`
// a map of camera name -> SPEC ("all" for every camera without its own).
// Relative histogram paths are relative to the file. Throws sail::Error
// naming the file, line and stream for an unknown stream or a bad SPEC.
LatencyConfig LoadLatencyConfig(const std::string& path);

// One latency in seconds per line ('#' comments allowed); throws for an
// unreadable file, a bad line or a latency outside [0, kMaxLatency_s] (with
// its line number), or no samples.
std::vector<double> LoadLatencyHistogram(const std::string& path);

// Seeded draws from a LatencySpec; the same spec and seed give the same sequence.
class LatencySampler {
 public:
  LatencySampler(LatencySpec spec, uint64_t seed);
  struct Draw {
    bool dropped = false;
    double delay_s = 0.0;
  };
  // A fixed delay plus its jitter, at most kMaxLatency_s.
  Draw Next();
  const LatencySpec& spec() const { return spec_; }

 private:
  double Uniform01();
  LatencySpec spec_;
  std::mt19937_64 engine_;
  int burst_left_ = 0;
};

// Items released at their send tick + delay (in ticks, so delays are
// tick-exact); items are returned in release order, ties in send order.
template <typename T>
class DelayLine {
 public:
  void Push(long long release_tick, T item) {
    // Keep sorted by release tick (stable for equal ticks).
    auto it = items_.end();
    while (it != items_.begin() && std::prev(it)->first > release_tick) --it;
    items_.insert(it, {release_tick, std::move(item)});
  }
  // Moves every item due at `tick` (release <= tick) into `out`; returns how many.
  int PopDue(long long tick, std::vector<T>* out) {
    int n = 0;
    while (!items_.empty() && items_.front().first <= tick) {
      out->push_back(std::move(items_.front().second));
      items_.pop_front();
      ++n;
    }
    return n;
  }
  size_t size() const { return items_.size(); }
  void Clear() { items_.clear(); }

 private:
  std::deque<std::pair<long long, T>> items_;
};

// Delay in whole ticks of dt_s (rounded to the nearest).
long long DelayTicks(double delay_s, double dt_s);

// The streams a served world delays, each drawing its own sequence per episode.
enum class LatencyStream { kRobotState, kRobotCommand, kGripper, kCamera };

// The one seed rule of injected latency: the draws of a stream in the episode
// seeded `episode_seed` are seeded episode_seed x 1000003 + the stream's slot,
// where robot i's state has slot 2i+1 and its command 2i+2, its gripper
// 1000+i and camera i 2000+i. Slots never collide: throws sail::Error for a
// robot index outside [0, 256) or a camera index outside [0, 1000).
uint64_t LatencyStreamSeed(uint64_t episode_seed, LatencyStream stream, int index);

// One latency-injected stream: an item sent at tick k arrives at k + a delay
// drawn from the stream's spec (in whole ticks), or is dropped. With a zero
// spec nothing is drawn and every item arrives at the tick it is sent.
// Arrival order is release order, ties in send order, so with jitter a later
// item can arrive before an earlier one, as over a real network.
template <typename T>
class DelayedStream {
 public:
  // Starts an episode: forgets the items in flight and draws from `spec`
  // seeded with `seed`; delays count ticks of dt_s (> 0). Precondition: the
  // spec passed ValidateLatencySpec.
  void Reset(const LatencySpec& spec, uint64_t seed, double dt_s) {
    SAIL_THROW_UNLESS(dt_s > 0, "DelayedStream: the tick period must be positive, got " << dt_s);
    line_.Clear();
    arrived_.clear();
    dt_s_ = dt_s;
    if (spec.is_zero()) {
      sampler_.reset();
    } else {
      sampler_.emplace(spec, seed);
    }
  }
  // False for a zero spec: every item arrives when it is sent.
  bool delays() const { return sampler_.has_value(); }
  // Sends `item` at `tick`; false when the draw dropped it (it never arrives).
  bool Send(long long tick, T item) {
    long long release_tick = tick;
    if (sampler_) {
      const LatencySampler::Draw d = sampler_->Next();
      if (d.dropped) return false;
      release_tick += DelayTicks(d.delay_s, dt_s_);
    }
    line_.Push(release_tick, std::move(item));
    return true;
  }
  // The items that arrive by `tick` and were not taken yet, in arrival
  // order. The vector is the stream's own and is reused by the next call.
  std::vector<T>& Arrived(long long tick) {
    arrived_.clear();
    line_.PopDue(tick, &arrived_);
    return arrived_;
  }
  size_t in_flight() const { return line_.size(); }

 private:
  std::optional<LatencySampler> sampler_;
  DelayLine<T> line_;
  std::vector<T> arrived_;
  double dt_s_ = 1.0;
};

// A delay that draws from `spec` rarely exceed, for planning around it:
// fixed + the uniform width, + 3 sigma of a normal, or the histogram's
// maximum. Drops are not counted.
double LatencyPlanningBound(const LatencySpec& spec);

}  // namespace sail
