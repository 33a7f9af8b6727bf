// A thin typed layer over Cyclone DDS's C API: a participant configured from
// the project's XML, and publishers/subscribers of the contract's messages.
// Only protocol/src includes DDS headers.
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "sail/protocol/messages.h"

namespace sail::protocol {

struct DdsConfig {
  int domain_id = 0;
  // Cyclone XML. Empty: $SAIL_DDS_CONFIG if set, else the shipped
  // protocol/config/cyclonedds-loopback.xml (loopback only).
  std::string config_file;
  // Before sleeping on a waitset, poll for data for up to this long. A
  // wake-up from a waitset costs more than a lockstep peer takes to answer
  // (docs/performance.md, DDS), so the lockstep server (which has nothing
  // else to do while it waits) polls 100 us. Clients keep
  // 0: on a 2-core machine a second polling peer takes the core that the
  // other side's receive thread needs, and a policy needs it for inference.
  double spin_wait_s = 0.0;
  // DDS Security (authentication, access control, encryption) for this
  // participant: a directory holding identity_ca.pem, identity.pem,
  // identity_key.pem, permissions_ca.pem, governance.p7s and permissions.p7s,
  // as scripts/make-robot-keys.sh (the robot command path) and
  // scripts/make-eval-keys.sh (the evaluation channel) make them. A secured
  // participant only talks to peers whose identity and permissions the same
  // CA signed, and only on the topics its permissions grant. Empty: none.
  std::string security_dir;
  // Exchange samples with participants of other processes on this host
  // through iceoryx shared memory (sail/protocol/shared_memory.h) when a
  // RouDi daemon runs; when none runs, UDP, said once on stderr. Discovery,
  // peers on other hosts and the samples of topics iceoryx cannot carry go
  // over UDP either way. All participants of one domain in a process share
  // its transport: the first one's setting decides, a later one that asks
  // otherwise is refused. Not with security_dir: iceoryx would hand samples
  // to any process of the host past DDS Security (refused).
  bool shared_memory = false;
};

// Whether SAIL_DDS_SHM=1 is set (0, unset or empty: no; anything else is
// refused): the commands' `--shm` for every command started with it.
bool SharedMemoryFromEnvironment();

// The highest DDS domain id: the RTPS port mapping (7400 + 250 * domain + ...)
// leaves none above it in the 16-bit port range.
constexpr int kMaxDomainId = 232;

// The highest domain id a secured participant can use: Cyclone's
// access-control plugin reads governance and permissions domain ids up to
// 230 only.
constexpr int kMaxSecuredDomainId = 230;

// Reads SAIL_DDS_DOMAIN (0..kMaxDomainId) from the environment; `fallback` otherwise.
int DomainFromEnvironment(int fallback = 0);

class Participant {
 public:
  // Throws sail::Error when the domain cannot be created (bad XML, no
  // loopback interface, ...) or the security files are missing or rejected.
  explicit Participant(const DdsConfig& config = {});
  ~Participant();
  Participant(const Participant&) = delete;
  Participant& operator=(const Participant&) = delete;
  int32_t handle() const { return participant_; }
  int domain_id() const { return domain_; }
  double spin_wait_s() const { return spin_wait_s_; }
  // Whether this participant's domain runs on shared memory (asked for, and
  // a RouDi was running when the domain was made).
  bool shared_memory() const { return shared_memory_; }

 private:
  int32_t domain_ = 0, participant_ = 0;
  double spin_wait_s_ = 0.0;
  bool shared_memory_ = false;
};

// Sensor: best-effort, keep last 1 (state, objects, clock, frames).
// Reliable: reliable, keep last 64 (commands, episode control).
// Latched: reliable, transient-local, keep last 1 (episode status).
// LatchedPerWriter: as Latched for each writer, readers keep the last 64
// samples, so a late reader gets the newest of every writer of a keyless
// topic (client health: one writer per client).
enum class Qos { kSensor, kReliable, kLatched, kLatchedPerWriter };

// The wire form of a message type: by default its own IDL type.
// ImageChunkWire carries an ImageMsg as the fixed-size ImageChunk_ instead
// (topics::ImageChunk; docs/dds.md, "Zero-copy frames"): on a shared-memory
// domain a Publisher writes it into a loaned iceoryx chunk, and a same-host
// Subscriber reads it in place, one copy of the pixels in all instead of
// Cyclone's serialising and deserialising of the variable form. Elsewhere
// (UDP) every sample carries the whole fixed-size array: it is for readers
// on the writer's host.
struct ImageChunkWire;

// The pixels an ImageChunk_ holds: a 640x480 rgb8 frame (921 600 bytes)
// and its JPEG or PNG, within the 1 MiB chunks of
// protocol/config/iceoryx-roudi.toml.
constexpr size_t kImageChunkBytes = 1000000;

// Whether a camera of this size streams on its image_chunk topic as well
// (width * height <= 640 * 480): what a server and a client decide alike.
constexpr bool StreamsImageChunks(int width_px, int height_px) {
  return width_px > 0 && height_px > 0 &&
         static_cast<long long>(width_px) * height_px <= 640LL * 480LL;
}

template <typename Msg, typename Wire = Msg>
class Publisher {
 public:
  Publisher(const Participant& participant, const std::string& topic, Qos qos);
  ~Publisher();
  Publisher(const Publisher&) = delete;
  Publisher& operator=(const Publisher&) = delete;
  // Throws sail::Error when DDS refuses the sample, or when it does not
  // fit a fixed-size wire form (an ImageChunkWire frame over kImageChunkBytes).
  void Publish(const Msg& msg);
  // Number of matched subscriptions (discovery has found them).
  int matched() const;
  // Whether samples leave through shared memory to same-host readers (the
  // domain is on shared memory and iceoryx takes this topic's QoS).
  bool shared_memory() const;
  // Whether Publish fills a loaned shared-memory chunk in place (a
  // fixed-size wire form on a shared-memory domain).
  bool zero_copy() const;

 private:
  int32_t topic_ = 0, writer_ = 0;
  // A fixed-size wire sample when no chunk can be loaned (UDP).
  std::vector<uint64_t> scratch_;
};

template <typename Msg, typename Wire = Msg>
class Subscriber {
 public:
  Subscriber(const Participant& participant, const std::string& topic, Qos qos);
  ~Subscriber();
  Subscriber(const Subscriber&) = delete;
  Subscriber& operator=(const Subscriber&) = delete;
  // Appends every sample received since the last call to `out` (oldest
  // first); returns how many. With `writers`, appends to it the instance
  // handle of each sample's writer (one per sample, in the same order):
  // samples of one writer have the same, another writer's differ. A
  // fixed-size sample that contradicts itself (an ImageChunk_ whose size is
  // over its array) is skipped.
  int Take(std::vector<Msg>* out, std::vector<uint64_t>* writers = nullptr);
  // Blocks until data is available or timeout_s passes; true when data is there.
  bool Wait(double timeout_s);
  int32_t reader() const { return reader_; }
  // Whether samples of same-host writers arrive through shared memory.
  bool shared_memory() const;
  // Whether Take reads them in place in the shared-memory chunk (a
  // fixed-size wire form on a shared-memory domain).
  bool zero_copy() const;

 private:
  int32_t topic_ = 0, reader_ = 0, waitset_ = 0, condition_ = 0;
  double spin_wait_s_ = 0.0;
  // A fixed-size wire sample that did not come through shared memory.
  std::vector<uint64_t> scratch_;
};

// One sample in the serialized form it travels in between participants: the
// 4-byte encapsulation header of DDS-RTPS (CDR or XCDR2, little or big
// endian) and the CDR body. Serialize writes little-endian CDR in the XCDR
// version the type needs. Deserialize is what a DataReader does with a
// remote writer's bytes: Cyclone's CDR normalisation checks every length,
// bound and alignment against the type before anything is read. It throws
// sail::Error naming the type and what is wrong: a short or unknown header,
// a body over kMaxSampleBytes, or bytes that are not a valid sample.
constexpr size_t kMaxSampleBytes = 64u << 20;
template <typename Msg>
std::vector<uint8_t> SerializeSample(const Msg& msg);
template <typename Msg>
Msg DeserializeSample(const uint8_t* data, size_t size);

// Waits on several subscribers at once.
class WaitSet {
 public:
  explicit WaitSet(const Participant& participant);
  ~WaitSet();
  WaitSet(const WaitSet&) = delete;
  WaitSet& operator=(const WaitSet&) = delete;
  template <typename Msg, typename Wire>
  void Attach(const Subscriber<Msg, Wire>& subscriber) {
    AttachReader(subscriber.reader());
  }
  // True when any attached subscriber has data; false on timeout.
  bool Wait(double timeout_s);

 private:
  void AttachReader(int32_t reader);
  int32_t waitset_ = 0;
  std::vector<int32_t> conditions_;
  double spin_wait_s_ = 0.0;
};

}  // namespace sail::protocol
