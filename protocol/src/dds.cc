#include "sail/protocol/dds.h"

#include <dds/dds.h>
#include <fcntl.h>
#include <sys/file.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <memory>
#include <mutex>
#include <sstream>
#include <thread>
#include <type_traits>

#include <dds/ddsc/dds_loan_api.h>
#include <dds/ddsi/ddsi_cdrstream.h>
#include <dds/ddsi/ddsi_serdata.h>
#include <dds/ddsi/ddsi_shm_transport.h>

#include "sail/common/check.h"
#include "sail/common/data_paths.h"
#include "sail/protocol/loopback_sockets.h"
#include "sail/protocol/shared_memory.h"
#include "sail_msgs.h"

namespace sail::protocol {
namespace {

// ---------------------------------------------------------------- domains

// Cyclone domains are per process; participants of one domain share it. The
// first participant creates it with our configuration, the last deletes it.
struct Domain {
  dds_entity_t entity = 0;
  int users = 0;
  bool asked_shared_memory = false, shared_memory = false;
  // Its configuration names loopback only: its receive sockets are bound to
  // the loopback device (sail/protocol/loopback_sockets.h).
  bool loopback_only = false;
};
struct DomainRegistry {
  std::mutex mutex;
  std::map<int, Domain> domains;
};
DomainRegistry& Domains() {
  static DomainRegistry registry;
  return registry;
}

// Appended to the configuration of a domain on shared memory: Cyclone's
// iceoryx transport, its own log at warnings. (dds_create_domain takes a
// comma-separated list of configuration fragments, later ones adding to
// earlier ones.)
constexpr const char* kSharedMemoryFragment =
    "<CycloneDDS><Domain Id=\"any\"><SharedMemory><Enable>true</Enable>"
    "<LogLevel>warn</LogLevel></SharedMemory></Domain></CycloneDDS>";

// Whether a domain asking for shared memory gets it: a RouDi must run, or
// Cyclone's iceoryx runtime would wait for one. Said once per process when
// it falls back.
bool RouDiServes() {
  if (RouDiRunning()) return true;
  static std::once_flag said;
  std::call_once(said, [] {
    std::fprintf(stderr,
                 "sail: DDS shared memory was asked for, but no iceoryx RouDi runs on this host "
                 "(no %s); using UDP. Start one with scripts/shm.sh start (docs/dds.md, "
                 "\"Shared memory\").\n",
                 "/tmp/roudi");
  });
  return false;
}

// iceoryx knows no DDS domains: a reader gets the chunks of every writer of
// its topic name on the host, whatever the writer's domain, and those of a
// writer it never matched pile up until publishing runs out of chunks. So
// one domain at a time has shared memory on a host. The first process to
// ask records its domain in kDomainClaim under an exclusive flock, then
// holds a shared one for the rest of its life; processes of that domain
// share the claim, a process of another domain (or a second domain of this
// process) gets UDP, said once.
constexpr const char* kDomainClaim = "/tmp/sail-shm-domain";

bool ClaimSharedMemoryDomain(int domain) {
  static int claimed = -1;  // this process's shared-memory domain
  static int fd = -1;       // kept open: the flock lives with it
  if (claimed == domain) return true;
  int holder = claimed;
  if (claimed < 0) {
    if (fd < 0) fd = ::open(kDomainClaim, O_CREAT | O_RDWR | O_CLOEXEC, 0666);
    for (int attempt = 0; fd >= 0 && attempt < 100 && holder < 0; ++attempt) {
      if (::flock(fd, LOCK_EX | LOCK_NB) == 0) {  // no other holder: claim it
        const std::string text = std::to_string(domain);
        const bool written = ::ftruncate(fd, 0) == 0 && ::pwrite(fd, text.data(), text.size(), 0) ==
                                                            static_cast<ssize_t>(text.size());
        ::flock(fd, LOCK_SH);
        if (written) claimed = domain;
        holder = written ? domain : -2;
        break;
      }
      char text[16] = {0};
      const ssize_t n = ::pread(fd, text, sizeof text - 1, 0);
      const int other = n > 0 ? std::atoi(text) : -1;
      if (other == domain && ::flock(fd, LOCK_SH | LOCK_NB) == 0) {
        claimed = domain;
        holder = domain;
      } else if (other >= 0 && other != domain) {
        holder = other;
      } else {
        std::this_thread::sleep_for(std::chrono::milliseconds(1));  // a claim being written
      }
    }
  }
  if (claimed == domain) return true;
  static std::once_flag said;
  std::call_once(said, [&] {
    if (holder >= 0)
      std::fprintf(stderr,
                   "sail: DDS shared memory on this host is taken by domain %d (iceoryx does not "
                   "keep DDS domains apart, so one domain at a time may use it); domain %d uses "
                   "UDP (docs/dds.md, \"Shared memory\").\n",
                   holder, domain);
    else
      std::fprintf(stderr,
                   "sail: DDS shared memory: cannot claim it for domain %d in %s (not writable, "
                   "or its claim unreadable); using UDP.\n",
                   domain, kDomainClaim);
  });
  return false;
}

std::string ReadConfig(const DdsConfig& config) {
  std::string path = config.config_file;
  if (path.empty()) {
    const char* env = std::getenv("SAIL_DDS_CONFIG");
    path = env && env[0] ? env : DataPath("protocol/config/cyclonedds-loopback.xml");
  }
  std::ifstream in(path);
  SAIL_THROW_UNLESS(in.good(), "DDS configuration '" << path << "' cannot be read");
  std::stringstream text;
  text << in.rdbuf();
  return text.str();
}

// ---------------------------------------------------------------- QoS

// `reader`: the QoS of a reader (kLatchedPerWriter keeps more there).
dds_qos_t* MakeQos(Qos kind, bool reader) {
  dds_qos_t* q = dds_create_qos();
  switch (kind) {
    case Qos::kSensor:
      dds_qset_reliability(q, DDS_RELIABILITY_BEST_EFFORT, 0);
      dds_qset_history(q, DDS_HISTORY_KEEP_LAST, 1);
      break;
    case Qos::kReliable:
      dds_qset_reliability(q, DDS_RELIABILITY_RELIABLE, DDS_SECS(1));
      dds_qset_history(q, DDS_HISTORY_KEEP_LAST, 64);
      break;
    case Qos::kLatched:
      dds_qset_reliability(q, DDS_RELIABILITY_RELIABLE, DDS_SECS(1));
      dds_qset_durability(q, DDS_DURABILITY_TRANSIENT_LOCAL);
      dds_qset_history(q, DDS_HISTORY_KEEP_LAST, 1);
      break;
    case Qos::kLatchedPerWriter:
      dds_qset_reliability(q, DDS_RELIABILITY_RELIABLE, DDS_SECS(1));
      dds_qset_durability(q, DDS_DURABILITY_TRANSIENT_LOCAL);
      dds_qset_history(q, DDS_HISTORY_KEEP_LAST, reader ? 64 : 1);
      break;
  }
  return q;
}

dds_entity_t Check(dds_entity_t e, const std::string& what) {
  SAIL_THROW_UNLESS(e != DDS_RETCODE_NOT_ALLOWED_BY_SECURITY,
                    "DDS: " << what
                            << " failed: not allowed by this participant's DDS Security "
                               "permissions (permissions.p7s of its --security keys; in the "
                               "bundles of scripts/make-robot-keys.sh a server publishes the "
                               "worlds' streams, a commander the commands, an observer nothing)");
  SAIL_THROW_UNLESS(e >= 0, "DDS: " << what << " failed: " << dds_strretcode(e));
  return e;
}

// ---------------------------------------------------------------- conversions

// Sequences point into the C++ vectors: dds_write serialises before return.
template <typename Seq, typename T>
Seq View(const std::vector<T>& v) {
  Seq s;
  s._maximum = s._length = static_cast<uint32_t>(v.size());
  s._buffer = const_cast<T*>(v.data());
  s._release = false;
  return s;
}

template <typename T, typename Seq>
void Copy(const Seq& s, std::vector<T>* out) {
  out->assign(s._buffer, s._buffer + s._length);
}

template <size_t N>
void CopyArray(const double (&in)[N], std::array<double, N>* out) {
  std::copy(in, in + N, out->begin());
}

template <size_t N>
void CopyArray(const std::array<double, N>& in, double (*out)[N]) {
  std::copy(in.begin(), in.end(), *out);
}

char* Str(const std::string& s) { return const_cast<char*>(s.c_str()); }
std::string Str(const char* s) { return s ? s : ""; }

// Each type's fields that are numbers, strings or fixed arrays, listed once
// and copied by name in either direction (C++ message to C sample and back:
// Str and CopyArray convert each way).
template <typename From, typename To>
void CopyClockFields(const From& f, To* t) {
  t->world = Str(f.world);
  t->tick = f.tick;
  t->sim_time_s = f.sim_time_s;
  t->real_time_factor = f.real_time_factor;
  t->late_ticks = f.late_ticks;
}

template <typename From, typename To>
void CopyObjectFields(const From& f, To* t) {
  t->name = Str(f.name);
  CopyArray(f.position_m, &t->position_m);
  CopyArray(f.orientation_xyzw, &t->orientation_xyzw);
  CopyArray(f.twist, &t->twist);
}

template <typename From, typename To>
void CopyArticulatedJointFields(const From& f, To* t) {
  t->name = Str(f.name);
  t->position = f.position;
  t->velocity = f.velocity;
}

template <typename From, typename To>
void CopyClothPointFields(const From& f, To* t) {
  t->name = Str(f.name);
  CopyArray(f.position_m, &t->position_m);
  CopyArray(f.velocity_m_s, &t->velocity_m_s);
}

template <typename From, typename To>
void CopyMarkFields(const From& f, To* t) {
  t->name = Str(f.name);
  CopyArray(f.start_m, &t->start_m);
  CopyArray(f.end_m, &t->end_m);
  t->width_m = f.width_m;
  t->remaining = f.remaining;
}

template <typename From, typename To>
void CopyCameraInfoFields(const From& f, To* t) {
  t->camera = Str(f.camera);
  t->tick = f.tick;
  t->stamp_s = f.stamp_s;
  t->width = f.width;
  t->height = f.height;
  t->fx = f.fx;
  t->fy = f.fy;
  t->cx = f.cx;
  t->cy = f.cy;
  t->near_m = f.near_m;
  t->far_m = f.far_m;
  CopyArray(f.position_m, &t->position_m);
  CopyArray(f.orientation_xyzw, &t->orientation_xyzw);
  t->attached_to = Str(f.attached_to);
}

template <typename From, typename To>
void CopyStreamHealthFields(const From& f, To* t) {
  t->stream = Str(f.stream);
  t->latency_median_s = f.latency_median_s;
  t->latency_p99_s = f.latency_p99_s;
  t->latency_max_s = f.latency_max_s;
  t->samples = f.samples;
  t->dropped = f.dropped;
}

template <typename From, typename To>
void CopyRobotHealthFields(const From& f, To* t) {
  t->robot = Str(f.robot);
  t->safe_stop = f.safe_stop;
  t->reason = Str(f.reason);
  t->commands_accepted = f.commands_accepted;
  t->commands_rejected = f.commands_rejected;
  t->torques_clamped = f.torques_clamped;
  t->actuation_latency_median_s = f.actuation_latency_median_s;
  t->actuation_latency_p99_s = f.actuation_latency_p99_s;
  t->actuation_latency_max_s = f.actuation_latency_max_s;
  t->states_dropped = f.states_dropped;
  t->commands_dropped = f.commands_dropped;
}

template <typename From, typename To>
void CopyEvalWorkerFields(const From& f, To* t) {
  t->worker = Str(f.worker);
  t->host = Str(f.host);
  t->heartbeat = f.heartbeat;
  t->busy = f.busy;
  t->jobs_done = f.jobs_done;
}

template <typename From, typename To>
void CopyEvalJobFields(const From& f, To* t) {
  t->worker = Str(f.worker);
  t->coordinator = Str(f.coordinator);
  t->job_id = f.job_id;
  t->spec_json = Str(f.spec_json);
}

template <typename From, typename To>
void CopyEvalResultFields(const From& f, To* t) {
  t->coordinator = Str(f.coordinator);
  t->worker = Str(f.worker);
  t->job_id = f.job_id;
  t->ok = f.ok;
  t->record_json = Str(f.record_json);
  t->error = Str(f.error);
}

// Per message type: the C type, its descriptor, and the two conversions.
template <typename Msg>
struct Traits;

template <>
struct Traits<ClockMsg> {
  using C = sail_msgs_msg_dds__Clock_;
  static const dds_topic_descriptor_t* desc() { return &sail_msgs_msg_dds__Clock__desc; }
  struct Out {
    C c{};  // zero until each field is set by name
  };
  static void ToC(const ClockMsg& m, Out* o) { CopyClockFields(m, &o->c); }
  static void FromC(const C& c, ClockMsg* m) { CopyClockFields(c, m); }
};

template <>
struct Traits<RobotStateMsg> {
  using C = sail_msgs_msg_dds__RobotState_;
  static const dds_topic_descriptor_t* desc() { return &sail_msgs_msg_dds__RobotState__desc; }
  struct Out {
    C c{};  // zero until each field is set by name
  };
  static void ToC(const RobotStateMsg& m, Out* o) {
    C& c = o->c;
    c.robot = Str(m.robot);
    c.episode = m.episode;
    c.tick = m.tick;
    c.stamp_s = m.stamp_s;
    c.q_rad = View<dds_sequence_double>(m.q_rad);
    c.qd_rad_s = View<dds_sequence_double>(m.qd_rad_s);
    c.tau_nm = View<dds_sequence_double>(m.tau_nm);
    CopyArray(m.ee_position_m, &c.ee_position_m);
    CopyArray(m.ee_orientation_xyzw, &c.ee_orientation_xyzw);
    CopyArray(m.ee_twist, &c.ee_twist);
    c.gripper_width_m = m.gripper_width_m;
    c.gripper_setpoint_m = m.gripper_setpoint_m;
    c.safe_stop = m.safe_stop;
  }
  static void FromC(const C& c, RobotStateMsg* m) {
    m->robot = Str(c.robot);
    m->episode = c.episode;
    m->tick = c.tick;
    m->stamp_s = c.stamp_s;
    Copy(c.q_rad, &m->q_rad);
    Copy(c.qd_rad_s, &m->qd_rad_s);
    Copy(c.tau_nm, &m->tau_nm);
    CopyArray(c.ee_position_m, &m->ee_position_m);
    CopyArray(c.ee_orientation_xyzw, &m->ee_orientation_xyzw);
    CopyArray(c.ee_twist, &m->ee_twist);
    m->gripper_width_m = c.gripper_width_m;
    m->gripper_setpoint_m = c.gripper_setpoint_m;
    m->safe_stop = c.safe_stop;
  }
};

template <>
struct Traits<JointCommandMsg> {
  using C = sail_msgs_msg_dds__JointCommand_;
  static const dds_topic_descriptor_t* desc() { return &sail_msgs_msg_dds__JointCommand__desc; }
  struct Out {
    C c{};  // zero until each field is set by name
  };
  static void ToC(const JointCommandMsg& m, Out* o) {
    C& c = o->c;
    c.robot = Str(m.robot);
    c.tick = m.tick;
    c.seq = m.seq;
    c.stamp_s = m.stamp_s;
    c.tau_nm = View<dds_sequence_double>(m.tau_nm);
    c.gripper_width_m = m.gripper_width_m;
    c.gripper_speed_m_s = m.gripper_speed_m_s;
    c.gripper_force_n = m.gripper_force_n;
  }
  static void FromC(const C& c, JointCommandMsg* m) {
    m->robot = Str(c.robot);
    m->tick = c.tick;
    m->seq = c.seq;
    m->stamp_s = c.stamp_s;
    Copy(c.tau_nm, &m->tau_nm);
    m->gripper_width_m = c.gripper_width_m;
    m->gripper_speed_m_s = c.gripper_speed_m_s;
    m->gripper_force_n = c.gripper_force_n;
  }
};

template <>
struct Traits<ObjectStatesMsg> {
  using C = sail_msgs_msg_dds__ObjectStates_;
  static const dds_topic_descriptor_t* desc() { return &sail_msgs_msg_dds__ObjectStates__desc; }
  struct Out {
    C c{};  // zero until each field is set by name
    std::vector<sail_msgs_msg_dds__ObjectState_> objects;
    std::vector<sail_msgs_msg_dds__ArticulatedJoint_> joints;
    std::vector<sail_msgs_msg_dds__ClothPoint_> cloth_points;
    std::vector<sail_msgs_msg_dds__Mark_> marks;
  };
  static void ToC(const ObjectStatesMsg& m, Out* o) {
    o->objects.resize(m.objects.size());
    for (size_t i = 0; i < m.objects.size(); ++i) CopyObjectFields(m.objects[i], &o->objects[i]);
    o->joints.resize(m.joints.size());
    for (size_t i = 0; i < m.joints.size(); ++i)
      CopyArticulatedJointFields(m.joints[i], &o->joints[i]);
    o->cloth_points.resize(m.cloth_points.size());
    for (size_t i = 0; i < m.cloth_points.size(); ++i)
      CopyClothPointFields(m.cloth_points[i], &o->cloth_points[i]);
    o->marks.resize(m.marks.size());
    for (size_t i = 0; i < m.marks.size(); ++i) CopyMarkFields(m.marks[i], &o->marks[i]);
    o->c.tick = m.tick;
    o->c.stamp_s = m.stamp_s;
    o->c.objects = View<dds_sequence_sail_msgs_msg_dds__ObjectState_>(o->objects);
    o->c.joints = View<dds_sequence_sail_msgs_msg_dds__ArticulatedJoint_>(o->joints);
    o->c.cloth_points = View<dds_sequence_sail_msgs_msg_dds__ClothPoint_>(o->cloth_points);
    o->c.marks = View<dds_sequence_sail_msgs_msg_dds__Mark_>(o->marks);
  }
  static void FromC(const C& c, ObjectStatesMsg* m) {
    m->tick = c.tick;
    m->stamp_s = c.stamp_s;
    m->objects.resize(c.objects._length);
    for (uint32_t i = 0; i < c.objects._length; ++i)
      CopyObjectFields(c.objects._buffer[i], &m->objects[i]);
    m->joints.resize(c.joints._length);
    for (uint32_t i = 0; i < c.joints._length; ++i)
      CopyArticulatedJointFields(c.joints._buffer[i], &m->joints[i]);
    m->cloth_points.resize(c.cloth_points._length);
    for (uint32_t i = 0; i < c.cloth_points._length; ++i)
      CopyClothPointFields(c.cloth_points._buffer[i], &m->cloth_points[i]);
    m->marks.resize(c.marks._length);
    for (uint32_t i = 0; i < c.marks._length; ++i) CopyMarkFields(c.marks._buffer[i], &m->marks[i]);
  }
};

// The fields an Image_ and an ImageChunk_ have alike.
template <typename From, typename To>
void CopyImageScalars(const From& f, To* t) {
  t->episode = f.episode;
  t->tick = f.tick;
  t->stamp_s = f.stamp_s;
  t->seq = f.seq;
  t->width = f.width;
  t->height = f.height;
}

template <>
struct Traits<ImageMsg> {
  using C = sail_msgs_msg_dds__Image_;
  static const dds_topic_descriptor_t* desc() { return &sail_msgs_msg_dds__Image__desc; }
  struct Out {
    C c{};  // zero until each field is set by name
  };
  static void ToC(const ImageMsg& m, Out* o) {
    C& c = o->c;
    c.camera = Str(m.camera);
    CopyImageScalars(m, &c);
    c.encoding = Str(m.encoding);
    c.data = View<dds_sequence_octet>(m.data);
  }
  static void FromC(const C& c, ImageMsg* m) {
    m->camera = Str(c.camera);
    CopyImageScalars(c, m);
    m->encoding = Str(c.encoding);
    Copy(c.data, &m->data);
  }
};

// A frame as one fixed-size sample (ImageChunkWire). Names longer than
// their arrays cannot be carried: ToC refuses them, as it refuses pixels over
// kImageChunkBytes, before a chunk is loaned.
template <>
struct Traits<ImageChunkWire> {
  using C = sail_msgs_msg_dds__ImageChunk_;
  static_assert(sizeof(C::data) == kImageChunkBytes, "ImageChunk_ and kImageChunkBytes differ");
  static constexpr bool kFixedSize = true;
  static const dds_topic_descriptor_t* desc() { return &sail_msgs_msg_dds__ImageChunk__desc; }
  static void CheckFits(const ImageMsg& m) {
    SAIL_THROW_UNLESS(m.data.size() <= kImageChunkBytes,
                      "camera '" << m.camera << "': a " << m.width << "x" << m.height << " "
                                 << m.encoding << " frame of " << m.data.size()
                                 << " bytes is over an image chunk (" << kImageChunkBytes
                                 << " bytes; protocol::StreamsImageChunks)");
    SAIL_THROW_UNLESS(
        m.camera.size() < sizeof(C::camera) && m.encoding.size() < sizeof(C::encoding),
        "camera '" << m.camera << "', encoding '" << m.encoding
                   << "': an image chunk holds names of up to " << sizeof(C::camera) - 1
                   << " and encodings of up to " << sizeof(C::encoding) - 1 << " characters");
  }
  // Writes every field but the bytes of `data` past the frame (in a loaned
  // chunk they are whatever the chunk held). Precondition: CheckFits(m).
  static void ToC(const ImageMsg& m, C* c) {
    CopyName(m.camera, &c->camera);
    CopyImageScalars(m, c);
    CopyName(m.encoding, &c->encoding);
    c->size = static_cast<uint32_t>(m.data.size());
    if (!m.data.empty()) std::memcpy(c->data, m.data.data(), m.data.size());
  }
  // `s` NUL-terminated and zero-padded in an octet array; precondition: it
  // is shorter than N.
  template <size_t N>
  static void CopyName(const std::string& s, uint8_t (*out)[N]) {
    std::memcpy(*out, s.data(), s.size());
    std::memset(*out + s.size(), 0, N - s.size());
  }
  template <size_t N>
  static bool Terminated(const uint8_t (&name)[N]) {
    return std::memchr(name, 0, N) != nullptr;
  }
  // Precondition: Terminated(name).
  template <size_t N>
  static std::string Name(const uint8_t (&name)[N]) {
    return std::string(reinterpret_cast<const char*>(name));
  }
  static bool Valid(const C& c) {
    return c.size <= sizeof c.data && Terminated(c.camera) && Terminated(c.encoding);
  }
  // Precondition: Valid(c).
  static void FromC(const C& c, ImageMsg* m) {
    m->camera = Name(c.camera);
    CopyImageScalars(c, m);
    m->encoding = Name(c.encoding);
    m->data.assign(c.data, c.data + c.size);
  }
};

// Whether a wire form is a fixed-size sample (Traits<...>::kFixedSize).
template <typename T, typename = void>
struct FixedSize : std::false_type {};
template <typename T>
struct FixedSize<T, std::void_t<decltype(T::kFixedSize)>> : std::true_type {};

// A buffer for one whole C in `scratch`, made on first use (a fixed-size
// wire sample written or read outside shared memory).
template <typename C>
void* ScratchSample(std::vector<uint64_t>* scratch) {
  if (scratch->empty()) scratch->assign(sizeof(C) / sizeof(uint64_t) + 1, 0);
  return scratch->data();
}

// A fixed-size sample where it lies in the iceoryx chunk it came in, or
// null when it did not come through shared memory.
template <typename C>
const C* InSharedMemory(const ddsi_serdata* d) {
  if (d->iox_chunk == nullptr || shm_get_data_state(d->iox_chunk) != IOX_CHUNK_CONTAINS_RAW_DATA)
    return nullptr;
  return static_cast<const C*>(d->iox_chunk);
}

// Takes a fixed-size wire's samples as Cyclone holds them (dds_takecdr): one
// that came through shared memory is read in its chunk, copying only what
// FromC copies; any other (over UDP, or from this process) is deserialised
// into a whole C in `scratch` first. dds_take would copy every sample whole
// into a buffer of its own, a megabyte for an ImageChunk_ of any frame.
template <typename Wire, typename Msg>
int TakeFixedSize(dds_entity_t reader, std::vector<uint64_t>* scratch, std::vector<Msg>* out,
                  std::vector<uint64_t>* writers) {
  using C = typename Traits<Wire>::C;
  constexpr uint32_t kBatch = 8;
  int total = 0;
  while (true) {
    ddsi_serdata* samples[kBatch];
    dds_sample_info_t infos[kBatch];
    const dds_return_t n = dds_takecdr(reader, samples, kBatch, infos, DDS_ANY_STATE);
    if (n <= 0) break;
    for (int i = 0; i < n; ++i) {
      const C* c = InSharedMemory<C>(samples[i]);
      if (infos[i].valid_data && c == nullptr) {
        void* sample = ScratchSample<C>(scratch);
        if (ddsi_serdata_to_sample(samples[i], sample, nullptr, nullptr))
          c = static_cast<const C*>(sample);
      }
      if (infos[i].valid_data && c != nullptr && Traits<Wire>::Valid(*c)) {
        out->emplace_back();
        Traits<Wire>::FromC(*c, &out->back());
        if (writers) writers->push_back(infos[i].publication_handle);
        ++total;
      }
      ddsi_serdata_unref(samples[i]);
    }
    if (n < static_cast<dds_return_t>(kBatch)) break;
  }
  return total;
}

template <>
struct Traits<CameraInfoMsg> {
  using C = sail_msgs_msg_dds__CameraInfo_;
  static const dds_topic_descriptor_t* desc() { return &sail_msgs_msg_dds__CameraInfo__desc; }
  struct Out {
    C c{};  // zero until each field is set by name
  };
  static void ToC(const CameraInfoMsg& m, Out* o) { CopyCameraInfoFields(m, &o->c); }
  static void FromC(const C& c, CameraInfoMsg* m) { CopyCameraInfoFields(c, m); }
};

template <>
struct Traits<EpisodeControlMsg> {
  using C = sail_msgs_msg_dds__EpisodeControl_;
  static const dds_topic_descriptor_t* desc() { return &sail_msgs_msg_dds__EpisodeControl__desc; }
  struct Out {
    C c{};  // zero until each field is set by name
  };
  static void ToC(const EpisodeControlMsg& m, Out* o) {
    o->c.request_id = m.request_id;
    o->c.action = static_cast<uint8_t>(m.action);
    o->c.seed = m.seed;
  }
  static void FromC(const C& c, EpisodeControlMsg* m) {
    m->request_id = c.request_id;
    m->action = static_cast<EpisodeAction>(c.action);
    m->seed = c.seed;
  }
};

using StreamHealthC = sail_msgs_msg_dds__StreamHealth_;
using StreamHealthSeq = dds_sequence_sail_msgs_msg_dds__StreamHealth_;

void StreamsToC(const std::vector<StreamHealthMsg>& in, std::vector<StreamHealthC>* out) {
  out->resize(in.size());
  for (size_t i = 0; i < in.size(); ++i) CopyStreamHealthFields(in[i], &(*out)[i]);
}

void StreamsFromC(const StreamHealthSeq& in, std::vector<StreamHealthMsg>* out) {
  out->resize(in._length);
  for (uint32_t i = 0; i < in._length; ++i) CopyStreamHealthFields(in._buffer[i], &(*out)[i]);
}

template <>
struct Traits<EpisodeStatusMsg> {
  using C = sail_msgs_msg_dds__EpisodeStatus_;
  static const dds_topic_descriptor_t* desc() { return &sail_msgs_msg_dds__EpisodeStatus__desc; }
  struct Out {
    C c{};  // zero until each field is set by name
    std::vector<sail_msgs_msg_dds__RobotHealth_> robots;
    std::vector<StreamHealthC> streams;
  };
  static void ToC(const EpisodeStatusMsg& m, Out* o) {
    o->robots.resize(m.robots.size());
    for (size_t i = 0; i < m.robots.size(); ++i) CopyRobotHealthFields(m.robots[i], &o->robots[i]);
    C& c = o->c;
    c.world = Str(m.world);
    c.last_request_id = m.last_request_id;
    c.state = static_cast<uint8_t>(m.state);
    c.episode = m.episode;
    c.seed = m.seed;
    c.tick = m.tick;
    c.time_s = m.time_s;
    c.t_max_s = m.t_max_s;
    c.physics_dt_s = m.physics_dt_s;
    c.control_period_ticks = m.control_period_ticks;
    c.success = m.success;
    c.message = Str(m.message);
    c.robots = View<dds_sequence_sail_msgs_msg_dds__RobotHealth_>(o->robots);
    StreamsToC(m.streams, &o->streams);
    c.streams = View<StreamHealthSeq>(o->streams);
  }
  static void FromC(const C& c, EpisodeStatusMsg* m) {
    m->world = Str(c.world);
    m->last_request_id = c.last_request_id;
    m->state = static_cast<EpisodeState>(c.state);
    m->episode = c.episode;
    m->seed = c.seed;
    m->tick = c.tick;
    m->time_s = c.time_s;
    m->t_max_s = c.t_max_s;
    m->physics_dt_s = c.physics_dt_s;
    m->control_period_ticks = c.control_period_ticks;
    m->success = c.success;
    m->message = Str(c.message);
    m->robots.resize(c.robots._length);
    for (uint32_t i = 0; i < c.robots._length; ++i)
      CopyRobotHealthFields(c.robots._buffer[i], &m->robots[i]);
    StreamsFromC(c.streams, &m->streams);
  }
};

// The description's joints, copied field by field in either direction.
template <typename From, typename To>
void CopyJointFields(const From& f, To* t) {
  t->name = Str(f.name);
  t->lower_rad = f.lower_rad;
  t->upper_rad = f.upper_rad;
  t->velocity_rad_s = f.velocity_rad_s;
  t->effort_nm = f.effort_nm;
}

// A robot's description without its joints (the caller converts those).
template <typename From, typename To>
void CopyRobotDescriptionFields(const From& f, To* t) {
  t->robot = Str(f.robot);
  t->model = Str(f.model);
  t->base_link = Str(f.base_link);
  t->tool_link = Str(f.tool_link);
  CopyArray(f.base_position_m, &t->base_position_m);
  CopyArray(f.base_orientation_xyzw, &t->base_orientation_xyzw);
  t->gripper_max_width_m = f.gripper_max_width_m;
  t->gripper_max_force_n = f.gripper_max_force_n;
  t->gripper_max_speed_m_s = f.gripper_max_speed_m_s;
  t->urdf_path = Str(f.urdf_path);
  t->urdf = Str(f.urdf);
}

std::vector<char*> StrViews(const std::vector<std::string>& v) {
  std::vector<char*> out;
  out.reserve(v.size());
  for (const std::string& s : v) out.push_back(Str(s));
  return out;
}

std::vector<std::string> Strings(const dds_sequence_string& s) {
  std::vector<std::string> out;
  for (uint32_t i = 0; i < s._length; ++i) out.push_back(Str(s._buffer[i]));
  return out;
}

template <>
struct Traits<WorldDescriptionMsg> {
  using C = sail_msgs_msg_dds__WorldDescription_;
  using RobotC = sail_msgs_msg_dds__RobotDescription_;
  using JointC = sail_msgs_msg_dds__JointDescription_;
  static const dds_topic_descriptor_t* desc() { return &sail_msgs_msg_dds__WorldDescription__desc; }
  struct Out {
    C c{};  // zero until each field is set by name
    std::vector<RobotC> robots;
    std::vector<std::vector<JointC>> joints;  // per robot
    std::vector<char*> cameras, objects, articulated_joints, cloth_points, marks;
  };
  static void ToC(const WorldDescriptionMsg& m, Out* o) {
    o->robots.assign(m.robots.size(), RobotC{});
    o->joints.resize(m.robots.size());
    for (size_t i = 0; i < m.robots.size(); ++i) {
      const RobotDescriptionMsg& r = m.robots[i];
      CopyRobotDescriptionFields(r, &o->robots[i]);
      o->joints[i].assign(r.joints.size(), JointC{});
      for (size_t j = 0; j < r.joints.size(); ++j) CopyJointFields(r.joints[j], &o->joints[i][j]);
      o->robots[i].joints = View<dds_sequence_sail_msgs_msg_dds__JointDescription_>(o->joints[i]);
    }
    o->cameras = StrViews(m.cameras);
    o->objects = StrViews(m.objects);
    o->articulated_joints = StrViews(m.joints);
    o->cloth_points = StrViews(m.cloth_points);
    o->marks = StrViews(m.marks);
    C& c = o->c;
    c.world = Str(m.world);
    CopyArray(m.gravity_m_s2, &c.gravity_m_s2);
    c.physics_dt_s = m.physics_dt_s;
    c.control_period_ticks = m.control_period_ticks;
    c.command_timeout_s = m.command_timeout_s;
    c.lockstep = m.lockstep;
    c.robots = View<dds_sequence_sail_msgs_msg_dds__RobotDescription_>(o->robots);
    c.cameras = View<dds_sequence_string>(o->cameras);
    c.objects = View<dds_sequence_string>(o->objects);
    c.joints = View<dds_sequence_string>(o->articulated_joints);
    c.cloth_points = View<dds_sequence_string>(o->cloth_points);
    c.marks = View<dds_sequence_string>(o->marks);
  }
  static void FromC(const C& c, WorldDescriptionMsg* m) {
    m->world = Str(c.world);
    CopyArray(c.gravity_m_s2, &m->gravity_m_s2);
    m->physics_dt_s = c.physics_dt_s;
    m->control_period_ticks = c.control_period_ticks;
    m->command_timeout_s = c.command_timeout_s;
    m->lockstep = c.lockstep;
    m->robots.resize(c.robots._length);
    for (uint32_t i = 0; i < c.robots._length; ++i) {
      const RobotC& r = c.robots._buffer[i];
      CopyRobotDescriptionFields(r, &m->robots[i]);
      m->robots[i].joints.resize(r.joints._length);
      for (uint32_t j = 0; j < r.joints._length; ++j)
        CopyJointFields(r.joints._buffer[j], &m->robots[i].joints[j]);
    }
    m->cameras = Strings(c.cameras);
    m->objects = Strings(c.objects);
    m->joints = Strings(c.joints);
    m->cloth_points = Strings(c.cloth_points);
    m->marks = Strings(c.marks);
  }
};

template <>
struct Traits<RosClockMsg> {
  using C = rosgraph_msgs_msg_dds__Clock_;
  static const dds_topic_descriptor_t* desc() { return &rosgraph_msgs_msg_dds__Clock__desc; }
  struct Out {
    C c{};
  };
  static void ToC(const RosClockMsg& m, Out* o) {
    o->c.clock.sec = m.sec;
    o->c.clock.nanosec = m.nanosec;
  }
  static void FromC(const C& c, RosClockMsg* m) {
    m->sec = c.clock.sec;
    m->nanosec = c.clock.nanosec;
  }
};

// A ROS message's header (std_msgs/Header) and the flattened sec, nanosec
// and frame_id of its C++ form, either way.
template <typename Msg, typename C>
void ToHeader(const Msg& m, C* c) {
  c->header.stamp.sec = m.sec;
  c->header.stamp.nanosec = m.nanosec;
  c->header.frame_id = Str(m.frame_id);
}

template <typename C, typename Msg>
void FromHeader(const C& c, Msg* m) {
  m->sec = c.header.stamp.sec;
  m->nanosec = c.header.stamp.nanosec;
  m->frame_id = Str(c.header.frame_id);
}

template <typename From, typename To>
void CopyRosImageFields(const From& f, To* t) {
  t->height = f.height;
  t->width = f.width;
  t->encoding = Str(f.encoding);
  t->is_bigendian = f.is_bigendian;
  t->step = f.step;
}

template <typename From, typename To>
void CopyRosCameraInfoFields(const From& f, To* t) {
  t->height = f.height;
  t->width = f.width;
  t->distortion_model = Str(f.distortion_model);
  CopyArray(f.k, &t->k);
  CopyArray(f.r, &t->r);
  CopyArray(f.p, &t->p);
  t->binning_x = f.binning_x;
  t->binning_y = f.binning_y;
  t->roi.x_offset = f.roi.x_offset;
  t->roi.y_offset = f.roi.y_offset;
  t->roi.height = f.roi.height;
  t->roi.width = f.roi.width;
  t->roi.do_rectify = f.roi.do_rectify;
}

template <>
struct Traits<RosImageMsg> {
  using C = sensor_msgs_msg_dds__Image_;
  static const dds_topic_descriptor_t* desc() { return &sensor_msgs_msg_dds__Image__desc; }
  struct Out {
    C c{};  // zero until each field is set by name
  };
  static void ToC(const RosImageMsg& m, Out* o) {
    ToHeader(m, &o->c);
    CopyRosImageFields(m, &o->c);
    o->c.data = View<dds_sequence_uint8>(m.data);
  }
  static void FromC(const C& c, RosImageMsg* m) {
    FromHeader(c, m);
    CopyRosImageFields(c, m);
    Copy(c.data, &m->data);
  }
};

template <>
struct Traits<RosCameraInfoMsg> {
  using C = sensor_msgs_msg_dds__CameraInfo_;
  static const dds_topic_descriptor_t* desc() { return &sensor_msgs_msg_dds__CameraInfo__desc; }
  struct Out {
    C c{};  // zero until each field is set by name
  };
  static void ToC(const RosCameraInfoMsg& m, Out* o) {
    ToHeader(m, &o->c);
    CopyRosCameraInfoFields(m, &o->c);
    o->c.d = View<dds_sequence_double>(m.d);
  }
  static void FromC(const C& c, RosCameraInfoMsg* m) {
    FromHeader(c, m);
    CopyRosCameraInfoFields(c, m);
    Copy(c.d, &m->d);
  }
};

template <>
struct Traits<ClientHealthMsg> {
  using C = sail_msgs_msg_dds__ClientHealth_;
  static const dds_topic_descriptor_t* desc() { return &sail_msgs_msg_dds__ClientHealth__desc; }
  struct Out {
    C c{};  // zero until each field is set by name
    std::vector<StreamHealthC> streams;
  };
  static void ToC(const ClientHealthMsg& m, Out* o) {
    StreamsToC(m.streams, &o->streams);
    C& c = o->c;
    c.world = Str(m.world);
    c.client = Str(m.client);
    c.episode = m.episode;
    c.time_s = m.time_s;
    c.streams = View<StreamHealthSeq>(o->streams);
  }
  static void FromC(const C& c, ClientHealthMsg* m) {
    m->world = Str(c.world);
    m->client = Str(c.client);
    m->episode = c.episode;
    m->time_s = c.time_s;
    StreamsFromC(c.streams, &m->streams);
  }
};

template <>
struct Traits<EvalWorkerMsg> {
  using C = sail_msgs_msg_dds__EvalWorker_;
  static const dds_topic_descriptor_t* desc() { return &sail_msgs_msg_dds__EvalWorker__desc; }
  struct Out {
    C c{};  // zero until each field is set by name
  };
  static void ToC(const EvalWorkerMsg& m, Out* o) { CopyEvalWorkerFields(m, &o->c); }
  static void FromC(const C& c, EvalWorkerMsg* m) { CopyEvalWorkerFields(c, m); }
};

template <>
struct Traits<EvalJobMsg> {
  using C = sail_msgs_msg_dds__EvalJob_;
  static const dds_topic_descriptor_t* desc() { return &sail_msgs_msg_dds__EvalJob__desc; }
  struct Out {
    C c{};  // zero until each field is set by name
  };
  static void ToC(const EvalJobMsg& m, Out* o) { CopyEvalJobFields(m, &o->c); }
  static void FromC(const C& c, EvalJobMsg* m) { CopyEvalJobFields(c, m); }
};

template <>
struct Traits<EvalResultMsg> {
  using C = sail_msgs_msg_dds__EvalResult_;
  static const dds_topic_descriptor_t* desc() { return &sail_msgs_msg_dds__EvalResult__desc; }
  struct Out {
    C c{};  // zero until each field is set by name
  };
  static void ToC(const EvalResultMsg& m, Out* o) { CopyEvalResultFields(m, &o->c); }
  static void FromC(const C& c, EvalResultMsg* m) { CopyEvalResultFields(c, m); }
};

// Sleeping on a waitset costs a thread wake-up per hop, and a lockstep peer
// usually answers sooner than that (docs/performance.md, DDS). Poll the
// conditions for up to `spin_s` first (DdsConfig::spin_wait_s).
bool SpinUntilTriggered(const dds_entity_t* conditions, size_t n, double spin_s, double timeout_s) {
  if (spin_s <= 0.0) return false;
  const auto start = std::chrono::steady_clock::now();
  const double budget = std::min(spin_s, timeout_s);
  do {
    for (size_t i = 0; i < n; ++i)
      if (dds_triggered(conditions[i]) > 0) return true;
  } while (std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count() <
           budget);
  return false;
}

// Polls the conditions for up to spin_s, then sleeps on the waitset for
// up to timeout_s; true when any condition triggered.
bool SpinThenWait(dds_entity_t waitset, const dds_entity_t* conditions, size_t n, double spin_s,
                  double timeout_s) {
  if (SpinUntilTriggered(conditions, n, spin_s, timeout_s)) return true;
  return dds_waitset_wait(waitset, nullptr, 0, static_cast<dds_duration_t>(timeout_s * 1e9)) > 0;
}

dds_entity_t MakeTopic(const Participant& p, const dds_topic_descriptor_t* desc,
                       const std::string& name) {
  return Check(dds_create_topic(p.handle(), desc, name.c_str(), nullptr, nullptr),
               "create topic '" + name + "'");
}

}  // namespace

const char* ToString(EpisodeState state) {
  switch (state) {
    case EpisodeState::kIdle:
      return "idle";
    case EpisodeState::kRunning:
      return "running";
    case EpisodeState::kStopped:
      return "stopped";
    case EpisodeState::kSucceeded:
      return "succeeded";
    case EpisodeState::kTimedOut:
      return "timed out";
  }
  return "unknown";
}

int DomainFromEnvironment(int fallback) {
  const char* env = std::getenv("SAIL_DDS_DOMAIN");
  if (!env || !env[0]) return fallback;
  char* end = nullptr;
  const long d = std::strtol(env, &end, 10);
  SAIL_THROW_UNLESS(
      end && *end == '\0' && d >= 0 && d <= kMaxDomainId,
      "SAIL_DDS_DOMAIN must be a DDS domain id in 0.." << kMaxDomainId << ", got '" << env << "'");
  return static_cast<int>(d);
}

bool SharedMemoryFromEnvironment() {
  const char* env = std::getenv("SAIL_DDS_SHM");
  if (!env || !env[0]) return false;
  const std::string v = env;
  SAIL_THROW_UNLESS(v == "0" || v == "1", "SAIL_DDS_SHM must be 0 or 1, got '" << v << "'");
  return v == "1";
}

// ---------------------------------------------------------------- Participant

namespace {

// A QoS that deletes itself.
using QosPtr = std::unique_ptr<dds_qos_t, decltype(&dds_delete_qos)>;

// Participant QoS naming the builtin security plugins and the key files of
// `dir` (DDS Security 1.1, section 9: the dds.sec.* properties).
QosPtr SecurityQos(const std::string& dir) {
  const std::string plugins = SAIL_DDS_SECURITY_PLUGIN_DIR;
  auto file = [&](const char* name) {
    const std::string path = std::filesystem::absolute(dir + "/" + name).string();
    SAIL_THROW_UNLESS(std::ifstream(path).good(),
                      "DDS Security: '" << path
                                        << "' is missing (scripts/make-robot-keys.sh and "
                                           "scripts/make-eval-keys.sh make the keys of a "
                                           "secured domain)");
    return "file:" + path;
  };
  const std::pair<const char*, std::string> props[] = {
      {"dds.sec.auth.library.path", plugins + "/libdds_security_auth.so"},
      {"dds.sec.auth.library.init", "init_authentication"},
      {"dds.sec.auth.library.finalize", "finalize_authentication"},
      {"dds.sec.auth.identity_ca", file("identity_ca.pem")},
      {"dds.sec.auth.identity_certificate", file("identity.pem")},
      {"dds.sec.auth.private_key", file("identity_key.pem")},
      {"dds.sec.access.library.path", plugins + "/libdds_security_ac.so"},
      {"dds.sec.access.library.init", "init_access_control"},
      {"dds.sec.access.library.finalize", "finalize_access_control"},
      {"dds.sec.access.permissions_ca", file("permissions_ca.pem")},
      {"dds.sec.access.governance", file("governance.p7s")},
      {"dds.sec.access.permissions", file("permissions.p7s")},
      {"dds.sec.crypto.library.path", plugins + "/libdds_security_crypto.so"},
      {"dds.sec.crypto.library.init", "init_crypto"},
      {"dds.sec.crypto.library.finalize", "finalize_crypto"},
  };
  QosPtr qos(dds_create_qos(), &dds_delete_qos);
  for (const auto& [name, value] : props) dds_qset_prop(qos.get(), name, value.c_str());
  return qos;
}

}  // namespace

Participant::Participant(const DdsConfig& config) {
  SAIL_THROW_UNLESS(config.domain_id >= 0 && config.domain_id <= kMaxDomainId,
                    "DDS domain id must be in 0.." << kMaxDomainId << ", got " << config.domain_id);
  SAIL_THROW_UNLESS(config.spin_wait_s >= 0.0 && config.spin_wait_s <= 0.01,
                    "DDS spin_wait_s must be in [0, 0.01] s, got " << config.spin_wait_s);
  SAIL_THROW_UNLESS(!config.shared_memory || config.security_dir.empty(),
                    "DDS shared memory and DDS Security do not go together: iceoryx hands "
                    "samples to every process on the host without Cyclone's access control or "
                    "encryption; drop --shm (or SAIL_DDS_SHM) or --security");
  SAIL_THROW_UNLESS(config.security_dir.empty() || config.domain_id <= kMaxSecuredDomainId,
                    "DDS Security: domain ids up to "
                        << kMaxSecuredDomainId
                        << " only (the access-control plugin reads no "
                           "higher), got "
                        << config.domain_id);
  // Key files are checked before anything is created.
  const QosPtr qos = config.security_dir.empty() ? QosPtr(nullptr, &dds_delete_qos)
                                                 : SecurityQos(config.security_dir);
  DomainRegistry& reg = Domains();
  std::lock_guard<std::mutex> lock(reg.mutex);
  auto it = reg.domains.find(config.domain_id);
  const bool new_domain = it == reg.domains.end();
  std::string xml = new_domain ? ReadConfig(config) : "";
  const bool loopback_only = new_domain ? ConfigIsLoopbackOnly(xml) : it->second.loopback_only;
  // Cyclone opens a domain's sockets as it creates the domain and its
  // participants: the ones that appear meanwhile on its ports are its.
  // Where they cannot be bound to loopback (no /proc, or the kernel
  // refuses), they stay on every address, said once.
  auto say_unbound = [](const std::string& why) {
    static std::once_flag said;
    std::call_once(said, [&] {
      std::fprintf(stderr,
                   "sail: %s; DDS listens on every interface (docs/dds.md, \"Security\": a "
                   "firewall rule drops its ports elsewhere).\n",
                   why.c_str());
    });
  };
  bool bind_to_loopback = loopback_only;
  std::vector<UdpSocketId> sockets_before;
  if (bind_to_loopback) {
    try {
      sockets_before = UdpSocketsOfThisProcess();
    } catch (const Error& e) {
      say_unbound(e.what());
      bind_to_loopback = false;
    }
  }
  if (new_domain) {
    Domain domain;
    domain.asked_shared_memory = config.shared_memory;
    domain.shared_memory =
        config.shared_memory && RouDiServes() && ClaimSharedMemoryDomain(config.domain_id);
    domain.loopback_only = loopback_only;
    if (domain.shared_memory) xml += std::string(",") + kSharedMemoryFragment;
    domain.entity = dds_create_domain(static_cast<dds_domainid_t>(config.domain_id), xml.c_str());
    SAIL_THROW_UNLESS(domain.entity >= 0, "DDS: cannot create domain "
                                              << config.domain_id << " from the configuration ("
                                              << dds_strretcode(domain.entity)
                                              << "); check the XML and the network interface");
    it = reg.domains.emplace(config.domain_id, domain).first;
  }
  SAIL_THROW_UNLESS(it->second.asked_shared_memory == config.shared_memory,
                    "DDS domain " << config.domain_id << " of this process was made "
                                  << (it->second.asked_shared_memory ? "with" : "without")
                                  << " shared memory; a participant "
                                  << (config.shared_memory ? "with" : "without")
                                  << " it cannot join it (give all of them the same setting)");
  shared_memory_ = it->second.shared_memory;
  domain_ = config.domain_id;
  spin_wait_s_ = config.spin_wait_s;
  participant_ =
      dds_create_participant(static_cast<dds_domainid_t>(config.domain_id), qos.get(), nullptr);
  if (participant_ < 0 && it->second.users == 0) {  // a domain no one uses: gone again
    dds_delete(it->second.entity);
    reg.domains.erase(it);
  }
  SAIL_THROW_UNLESS(participant_ >= 0 || config.security_dir.empty(),
                    "DDS Security: the keys in '"
                        << config.security_dir << "' are rejected (" << dds_strretcode(participant_)
                        << "): identity.pem must be signed by identity_ca.pem, and permissions.p7s "
                           "and governance.p7s by permissions_ca.pem, with a grant for "
                           "identity.pem's subject on domain "
                        << config.domain_id
                        << " (scripts/make-robot-keys.sh and make-eval-keys.sh make such sets)");
  Check(participant_, "create participant");
  ++it->second.users;
  if (bind_to_loopback) {
    // The domain's RTPS ports in Cyclone's default port mapping (7400 +
    // 250 d, 250 ports); before Linux 5.7 an unprivileged process may not
    // bind a socket to a device.
    const int first_port = 7400 + 250 * config.domain_id;
    try {
      BindNewUdpSocketsToLoopback(sockets_before, first_port, first_port + 249);
    } catch (const Error& e) {
      say_unbound(e.what());
    }
  }
}

Participant::~Participant() {
  dds_delete(participant_);
  DomainRegistry& reg = Domains();
  std::lock_guard<std::mutex> lock(reg.mutex);
  auto it = reg.domains.find(domain_);
  if (it != reg.domains.end() && --it->second.users == 0) {
    dds_delete(it->second.entity);
    reg.domains.erase(it);
  }
}

// ---------------------------------------------------------------- Publisher

template <typename Msg, typename Wire>
Publisher<Msg, Wire>::Publisher(const Participant& p, const std::string& topic, Qos qos) {
  topic_ = MakeTopic(p, Traits<Wire>::desc(), topic);
  dds_qos_t* q = MakeQos(qos, false);
  writer_ = dds_create_writer(p.handle(), topic_, q, nullptr);
  dds_delete_qos(q);
  Check(writer_, "create writer for '" + topic + "'");
}

template <typename Msg, typename Wire>
Publisher<Msg, Wire>::~Publisher() {
  dds_delete(writer_);
  dds_delete(topic_);
}

template <typename Msg, typename Wire>
void Publisher<Msg, Wire>::Publish(const Msg& msg) {
  dds_return_t rc = DDS_RETCODE_OK;
  if constexpr (FixedSize<Traits<Wire>>::value) {
    // Checked before a chunk is loaned: a refused frame holds none.
    Traits<Wire>::CheckFits(msg);
    using C = typename Traits<Wire>::C;
    void* sample = nullptr;
    if (zero_copy()) {
      rc = dds_loan_sample(writer_, &sample);
      SAIL_THROW_UNLESS(rc == DDS_RETCODE_OK,
                        "DDS: no shared-memory chunk to loan: " << dds_strretcode(rc));
    } else {
      sample = ScratchSample<C>(&scratch_);
    }
    // dds_write hands a loaned chunk to the readers, or returns it when it fails.
    Traits<Wire>::ToC(msg, static_cast<C*>(sample));
    rc = dds_write(writer_, sample);
  } else {
    thread_local typename Traits<Wire>::Out out;
    Traits<Wire>::ToC(msg, &out);
    rc = dds_write(writer_, &out.c);
  }
  SAIL_THROW_UNLESS(rc == DDS_RETCODE_OK, "DDS: write failed: " << dds_strretcode(rc));
}

template <typename Msg, typename Wire>
int Publisher<Msg, Wire>::matched() const {
  dds_publication_matched_status_t status;
  if (dds_get_publication_matched_status(writer_, &status) != DDS_RETCODE_OK) return 0;
  return static_cast<int>(status.current_count);
}

template <typename Msg, typename Wire>
bool Publisher<Msg, Wire>::shared_memory() const {
  return dds_is_shared_memory_available(writer_);
}

template <typename Msg, typename Wire>
bool Publisher<Msg, Wire>::zero_copy() const {
  return FixedSize<Traits<Wire>>::value && dds_is_loan_available(writer_);
}

// ---------------------------------------------------------------- Subscriber

template <typename Msg, typename Wire>
Subscriber<Msg, Wire>::Subscriber(const Participant& p, const std::string& topic, Qos qos)
    : spin_wait_s_(p.spin_wait_s()) {
  topic_ = MakeTopic(p, Traits<Wire>::desc(), topic);
  dds_qos_t* q = MakeQos(qos, true);
  reader_ = dds_create_reader(p.handle(), topic_, q, nullptr);
  dds_delete_qos(q);
  Check(reader_, "create reader for '" + topic + "'");
  waitset_ = Check(dds_create_waitset(p.handle()), "create waitset");
  condition_ = Check(dds_create_readcondition(reader_, DDS_ANY_STATE), "create read condition");
  Check(dds_waitset_attach(waitset_, condition_, 0), "attach read condition");
}

template <typename Msg, typename Wire>
Subscriber<Msg, Wire>::~Subscriber() {
  dds_delete(waitset_);
  dds_delete(condition_);
  dds_delete(reader_);
  dds_delete(topic_);
}

template <typename Msg, typename Wire>
bool Subscriber<Msg, Wire>::shared_memory() const {
  return dds_is_shared_memory_available(reader_);
}

template <typename Msg, typename Wire>
bool Subscriber<Msg, Wire>::zero_copy() const {
  return FixedSize<Traits<Wire>>::value && dds_is_loan_available(reader_);
}

template <typename Msg, typename Wire>
int Subscriber<Msg, Wire>::Take(std::vector<Msg>* out, std::vector<uint64_t>* writers) {
  if constexpr (FixedSize<Traits<Wire>>::value) {
    return TakeFixedSize<Wire>(reader_, &scratch_, out, writers);
  }
  constexpr int kBatch = 32;
  int total = 0;
  while (true) {
    void* samples[kBatch] = {nullptr};
    dds_sample_info_t infos[kBatch];
    const dds_return_t n = dds_take(reader_, samples, infos, kBatch, kBatch);
    if (n <= 0) break;
    for (int i = 0; i < n; ++i) {
      if (!infos[i].valid_data) continue;
      out->emplace_back();
      Traits<Wire>::FromC(*static_cast<const typename Traits<Wire>::C*>(samples[i]), &out->back());
      if (writers) writers->push_back(infos[i].publication_handle);
      ++total;
    }
    dds_return_loan(reader_, samples, n);
    if (n < kBatch) break;
  }
  return total;
}

template <typename Msg, typename Wire>
bool Subscriber<Msg, Wire>::Wait(double timeout_s) {
  return SpinThenWait(waitset_, &condition_, 1, spin_wait_s_, timeout_s);
}

// ---------------------------------------------------------------- WaitSet

WaitSet::WaitSet(const Participant& p) : spin_wait_s_(p.spin_wait_s()) {
  waitset_ = Check(dds_create_waitset(p.handle()), "create waitset");
}

WaitSet::~WaitSet() {
  dds_delete(waitset_);
  for (auto c : conditions_) dds_delete(c);
}

void WaitSet::AttachReader(int32_t reader) {
  const dds_entity_t c =
      Check(dds_create_readcondition(reader, DDS_ANY_STATE), "create read condition");
  Check(dds_waitset_attach(waitset_, c, 0), "attach read condition");
  conditions_.push_back(c);
}

bool WaitSet::Wait(double timeout_s) {
  return SpinThenWait(waitset_, conditions_.data(), conditions_.size(), spin_wait_s_, timeout_s);
}

// ---------------------------------------------------------------- wire form

namespace {

// The second byte of the encapsulation identifier (DDS-RTPS 10.5, DDS-XTypes
// 7.6.3.1.2); the first is 0 for these four.
constexpr uint8_t kCdrBe = 0x00, kCdrLe = 0x01, kCdr2Be = 0x06, kCdr2Le = 0x07;
constexpr uint32_t kXcdr1 = 1, kXcdr2 = 2;  // Cyclone's CDR_ENC_VERSION_1 and _2

}  // namespace

template <typename Msg>
std::vector<uint8_t> SerializeSample(const Msg& msg) {
  const dds_topic_descriptor_t* desc = Traits<Msg>::desc();
  const uint32_t xcdr = dds_stream_minimum_xcdr_version(desc->m_ops);
  typename Traits<Msg>::Out out;
  Traits<Msg>::ToC(msg, &out);
  dds_ostreamLE_t os;
  dds_ostreamLE_init(&os, 256, xcdr);
  dds_stream_writeLE(&os, reinterpret_cast<const char*>(&out.c), desc->m_ops);
  std::vector<uint8_t> bytes = {0x00, xcdr == kXcdr2 ? kCdr2Le : kCdrLe, 0x00, 0x00};
  bytes.insert(bytes.end(), os.x.m_buffer, os.x.m_buffer + os.x.m_index);
  dds_ostreamLE_fini(&os);
  return bytes;
}

template <typename Msg>
Msg DeserializeSample(const uint8_t* data, size_t size) {
  const dds_topic_descriptor_t* desc = Traits<Msg>::desc();
  const std::string type = desc->m_typename;
  SAIL_THROW_UNLESS(data != nullptr && size >= 4, "a serialized " << type
                                                                  << " sample starts with a 4-byte "
                                                                     "encapsulation header; got "
                                                                  << size << " bytes");
  SAIL_THROW_UNLESS(size - 4 <= kMaxSampleBytes,
                    "a serialized " << type << " sample of " << size - 4 << " bytes exceeds the "
                                    << kMaxSampleBytes << " allowed");
  const uint8_t id = data[1];
  SAIL_THROW_UNLESS(
      data[0] == 0x00 && (id == kCdrBe || id == kCdrLe || id == kCdr2Be || id == kCdr2Le),
      "a serialized " << type << " sample has encapsulation 0x" << std::hex
                      << static_cast<int>(data[0]) * 256 + id << std::dec
                      << "; only CDR (0x0000, 0x0001) and XCDR2 (0x0006, 0x0007) "
                         "carry this type");
  // Cyclone 0.10.2 (Debian 12) bounds-checks XCDR2 8-byte data for 4 bytes
  // of room per value (their XCDR2 alignment) and then takes all 8: a sample
  // cut inside its last double, or inside an array or sequence of them
  // (`tau_nm`), passes its check with `used` past its end, and is then read up
  // to half of that data past the end and, when big-endian, byte-swapped
  // there (heap corruption found by fuzz/joint_command_fuzzer). Big-endian
  // XCDR2 is refused before Cyclone touches it (no writer of these @final
  // types produces it: Cyclone writes XCDR1 for them); little-endian
  // normalisation writes nothing to 8-byte data, and a sample whose members
  // end beyond its bytes is refused below, before anything reads it.
  SAIL_THROW_UNLESS(id != kCdr2Be, "a serialized "
                                       << type
                                       << " sample is XCDR2 big-endian (encapsulation 0x0006), "
                                          "which Cyclone DDS 0.10 cannot decode safely; send "
                                          "CDR (0x0000 or 0x0001) or XCDR2 little-endian (0x0007)");
  const uint32_t xcdr = id == kCdr2Le ? kXcdr2 : kXcdr1;
  SAIL_THROW_UNLESS(xcdr >= dds_stream_minimum_xcdr_version(desc->m_ops),
                    "a serialized " << type << " sample is XCDR1; the type needs XCDR2");
  const bool swap = id == kCdrBe;  // this host is little-endian (x86-64, arm64)
  // Normalisation byte-swaps in place: work on a copy. A little zeroed slack
  // past the end keeps the buffer non-empty and is defence in depth; the
  // check of `used` below is what keeps every read inside the sample.
  constexpr uint32_t kSlackBytes = 8;
  const uint32_t body_size = static_cast<uint32_t>(size - 4);
  std::vector<char> body(body_size + kSlackBytes, 0);
  std::copy(data + 4, data + size, body.begin());
  uint32_t used = 0;
  SAIL_THROW_UNLESS(
      dds_stream_normalize_data(body.data(), &used, body_size, swap, xcdr, desc->m_ops) != nullptr,
      "a serialized " << type << " sample of " << body_size
                      << " bytes is not a valid sample of its type (a length, "
                         "bound or value that Cyclone's CDR check refuses)");
  SAIL_THROW_UNLESS(used <= body_size, "a serialized " << type << " sample of " << body_size
                                                       << " bytes ends inside a member (its "
                                                          "members need "
                                                       << used << " bytes)");
  typename Traits<Msg>::C c{};
  dds_istream_t is;
  dds_istream_init(&is, used, body.data(), xcdr);
  dds_stream_read(&is, reinterpret_cast<char*>(&c), desc->m_ops);
  dds_istream_fini(&is);
  Msg msg;
  Traits<Msg>::FromC(c, &msg);
  dds_stream_free_sample(&c, desc->m_ops);
  return msg;
}

#define SAIL_WIRE_FORM(Msg)                                       \
  template std::vector<uint8_t> SerializeSample<Msg>(const Msg&); \
  template Msg DeserializeSample<Msg>(const uint8_t*, size_t);
SAIL_WIRE_FORM(ClockMsg)
SAIL_WIRE_FORM(RobotStateMsg)
SAIL_WIRE_FORM(JointCommandMsg)
SAIL_WIRE_FORM(ObjectStatesMsg)
SAIL_WIRE_FORM(EpisodeControlMsg)
SAIL_WIRE_FORM(EpisodeStatusMsg)
SAIL_WIRE_FORM(ImageMsg)
SAIL_WIRE_FORM(CameraInfoMsg)
SAIL_WIRE_FORM(ClientHealthMsg)
SAIL_WIRE_FORM(WorldDescriptionMsg)
SAIL_WIRE_FORM(RosClockMsg)
SAIL_WIRE_FORM(RosImageMsg)
SAIL_WIRE_FORM(RosCameraInfoMsg)
SAIL_WIRE_FORM(EvalWorkerMsg)
SAIL_WIRE_FORM(EvalJobMsg)
SAIL_WIRE_FORM(EvalResultMsg)
#undef SAIL_WIRE_FORM

template class Publisher<ClockMsg>;
template class Publisher<RobotStateMsg>;
template class Publisher<JointCommandMsg>;
template class Publisher<ObjectStatesMsg>;
template class Publisher<EpisodeControlMsg>;
template class Publisher<EpisodeStatusMsg>;
template class Publisher<ImageMsg>;
template class Publisher<CameraInfoMsg>;
template class Publisher<ClientHealthMsg>;
template class Publisher<WorldDescriptionMsg>;
template class Subscriber<WorldDescriptionMsg>;
template class Publisher<RosClockMsg>;
template class Subscriber<RosClockMsg>;
template class Publisher<RosImageMsg>;
template class Subscriber<RosImageMsg>;
template class Publisher<RosCameraInfoMsg>;
template class Subscriber<RosCameraInfoMsg>;
template class Subscriber<ClientHealthMsg>;
template class Subscriber<ImageMsg>;
template class Publisher<ImageMsg, ImageChunkWire>;
template class Subscriber<ImageMsg, ImageChunkWire>;
template class Subscriber<CameraInfoMsg>;
template class Subscriber<ClockMsg>;
template class Subscriber<RobotStateMsg>;
template class Subscriber<JointCommandMsg>;
template class Subscriber<ObjectStatesMsg>;
template class Subscriber<EpisodeControlMsg>;
template class Subscriber<EpisodeStatusMsg>;
template class Publisher<EvalWorkerMsg>;
template class Subscriber<EvalWorkerMsg>;
template class Publisher<EvalJobMsg>;
template class Subscriber<EvalJobMsg>;
template class Publisher<EvalResultMsg>;
template class Subscriber<EvalResultMsg>;

}  // namespace sail::protocol
