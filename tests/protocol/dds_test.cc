// Messages survive a round trip through Cyclone DDS on loopback, field by field.
#include "sail/protocol/dds.h"

#include <gtest/gtest.h>

#include <unistd.h>

#include <chrono>
#include <thread>
#include <tuple>

#include "../test_domain.h"
#include "sail/common/check.h"
#include "sail/protocol/topics.h"

namespace sail::protocol {
namespace {

DdsConfig TestDomain() {
  DdsConfig c;
  c.domain_id = testing::ClaimTestDomain();  // parallel tests never share a domain
  c.config_file = std::string(SAIL_TEST_DATA_DIR) + "/protocol/config/cyclonedds-loopback.xml";
  return c;
}

template <typename Msg, typename Wire = Msg>
Msg RoundTrip(const Msg& sent, const std::string& topic, Qos qos) {
  Participant a(TestDomain()), b(TestDomain());
  Subscriber<Msg, Wire> sub(b, topic, qos);
  Publisher<Msg, Wire> pub(a, topic, qos);
  for (int i = 0; i < 200 && pub.matched() == 0; ++i)
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  EXPECT_GT(pub.matched(), 0) << "discovery failed on loopback";
  std::vector<Msg> got;
  for (int i = 0; i < 50 && got.empty(); ++i) {
    pub.Publish(sent);
    sub.Wait(0.1);
    sub.Take(&got);
  }
  EXPECT_FALSE(got.empty());
  return got.empty() ? Msg{} : got.back();
}

TEST(Dds, RobotStateRoundTrip) {
  RobotStateMsg m;
  m.robot = "panda";
  m.tick = 42;
  m.stamp_s = 0.042;
  m.q_rad = {0.1, -0.2, 0.3, -2.0, 0.0, 1.5, 0.7};
  m.qd_rad_s = {1, 2, 3, 4, 5, 6, 7};
  m.tau_nm = {-1, -2, -3, -4, -5, -6, -7};
  m.ee_position_m = {0.3, 0.0, 0.5};
  m.ee_orientation_xyzw = {1, 0, 0, 0};
  m.ee_twist = {1, 2, 3, 4, 5, 6};
  m.gripper_width_m = 0.05;
  m.safe_stop = true;
  const RobotStateMsg r = RoundTrip(m, topics::RobotState("w", "panda"), Qos::kSensor);
  EXPECT_EQ(r.robot, "panda");
  EXPECT_EQ(r.tick, 42);
  EXPECT_EQ(r.q_rad, m.q_rad);
  EXPECT_EQ(r.qd_rad_s, m.qd_rad_s);
  EXPECT_EQ(r.tau_nm, m.tau_nm);
  EXPECT_EQ(r.ee_position_m, m.ee_position_m);
  EXPECT_EQ(r.ee_orientation_xyzw, m.ee_orientation_xyzw);
  EXPECT_EQ(r.ee_twist, m.ee_twist);
  EXPECT_DOUBLE_EQ(r.gripper_width_m, 0.05);
  EXPECT_TRUE(r.safe_stop);
}

auto Fields(const ImageMsg& i) {
  return std::make_tuple(i.camera, i.episode, i.tick, i.stamp_s, i.seq, i.width, i.height,
                         i.encoding, i.data);
}

ImageMsg Frame(uint32_t width, uint32_t height, const std::string& encoding, size_t bytes) {
  ImageMsg m;
  m.camera = "front";
  m.episode = 7;
  m.tick = 1234;
  m.stamp_s = 1.234;
  m.seq = 99;
  m.width = width;
  m.height = height;
  m.encoding = encoding;
  m.data.resize(bytes);
  for (size_t i = 0; i < bytes; ++i) m.data[i] = static_cast<uint8_t>(i * 31 + 5);
  return m;
}

TEST(Dds, AFrameArrivesWholeAsAnImageChunkWithOnlyItsOwnBytes) {
  // The largest rgb8 frame a chunk takes, then a smaller compressed one.
  for (const ImageMsg& m :
       {Frame(640, 480, "rgb8", 640u * 480u * 3u), Frame(128, 96, "jpeg", 777)}) {
    const ImageMsg r =
        RoundTrip<ImageMsg, ImageChunkWire>(m, topics::ImageChunk("w", "front"), Qos::kSensor);
    EXPECT_EQ(Fields(r), Fields(m));
  }
}

TEST(Dds, AnImageChunkRefusesAFrameItCannotHoldAndSaysWhy) {
  Participant p(TestDomain());
  Publisher<ImageMsg, ImageChunkWire> pub(p, topics::ImageChunk("w", "front"), Qos::kSensor);
  EXPECT_FALSE(pub.zero_copy()) << "not on shared memory";
  try {
    pub.Publish(Frame(1280, 720, "rgb8", 1280u * 720u * 3u));
    ADD_FAILURE() << "a 1280x720 frame does not fit";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("over an image chunk"), std::string::npos) << e.what();
  }
  ImageMsg long_name = Frame(8, 8, "rgb8", 192);
  long_name.camera = std::string(64, 'c');
  EXPECT_THROW(pub.Publish(long_name), Error);
  ImageMsg long_encoding = Frame(8, 8, "rgb8", 192);
  long_encoding.encoding = std::string(16, 'e');
  EXPECT_THROW(pub.Publish(long_encoding), Error);
  // Names one shorter than their arrays fit.
  long_name.camera.pop_back();
  EXPECT_NO_THROW(pub.Publish(long_name));
}

TEST(Dds, CamerasOfUpTo640x480PixelsStreamImageChunks) {
  EXPECT_TRUE(StreamsImageChunks(640, 480));
  EXPECT_TRUE(StreamsImageChunks(128, 128));
  EXPECT_TRUE(StreamsImageChunks(1280, 240));  // the same pixels
  EXPECT_FALSE(StreamsImageChunks(641, 480));
  EXPECT_FALSE(StreamsImageChunks(1280, 720));
  EXPECT_FALSE(StreamsImageChunks(0, 480));
  EXPECT_FALSE(StreamsImageChunks(-640, -480));
  EXPECT_GE(kImageChunkBytes, 640u * 480u * 3u);
}

TEST(Dds, CommandObjectsAndStatusRoundTrip) {
  JointCommandMsg c;
  c.robot = "arm_a";
  c.tick = 7;
  c.seq = 99;
  c.tau_nm = {1.5, 2.5};
  c.gripper_force_n = 33;
  const JointCommandMsg rc = RoundTrip(c, topics::JointCommand("w", "arm_a"), Qos::kReliable);
  EXPECT_EQ(rc.seq, 99u);
  EXPECT_EQ(rc.tau_nm, c.tau_nm);
  EXPECT_DOUBLE_EQ(rc.gripper_force_n, 33);

  ObjectStatesMsg o;
  o.tick = 3;
  o.objects = {{"cube", {1, 2, 3}, {0, 0, 0, 1}, {}},
               {"cup", {4, 5, 6}, {0, 1, 0, 0}, {1, 1, 1, 1, 1, 1}}};
  o.joints = {{"cabinet/drawer_slide", 0.125, -0.25}, {"oven/door", 1.5, 0.5}};
  o.cloth_points = {{"cloth/c00", {0.1, 0.2, 0.3}, {-1, -2, -3}}, {"cloth/c11", {4, 5, 6}, {}}};
  o.marks = {{"line", {0.4, 0.05, 0.012}, {0.58, 0.07, 0.012}, 0.012, 0.375}};
  const ObjectStatesMsg ro = RoundTrip(o, topics::ObjectStates("w"), Qos::kSensor);
  ASSERT_EQ(ro.objects.size(), 2u);
  EXPECT_EQ(ro.objects[1].name, "cup");
  EXPECT_EQ(ro.objects[1].position_m, o.objects[1].position_m);
  ASSERT_EQ(ro.joints.size(), 2u);
  for (size_t j = 0; j < 2; ++j)
    EXPECT_EQ(std::make_tuple(ro.joints[j].name, ro.joints[j].position, ro.joints[j].velocity),
              std::make_tuple(o.joints[j].name, o.joints[j].position, o.joints[j].velocity));
  ASSERT_EQ(ro.cloth_points.size(), 2u);
  for (size_t j = 0; j < 2; ++j)
    EXPECT_EQ(std::make_tuple(ro.cloth_points[j].name, ro.cloth_points[j].position_m,
                              ro.cloth_points[j].velocity_m_s),
              std::make_tuple(o.cloth_points[j].name, o.cloth_points[j].position_m,
                              o.cloth_points[j].velocity_m_s));
  ASSERT_EQ(ro.marks.size(), 1u);
  EXPECT_EQ(std::make_tuple(ro.marks[0].name, ro.marks[0].start_m, ro.marks[0].end_m,
                            ro.marks[0].width_m, ro.marks[0].remaining),
            std::make_tuple(o.marks[0].name, o.marks[0].start_m, o.marks[0].end_m,
                            o.marks[0].width_m, o.marks[0].remaining));

  EpisodeStatusMsg s;
  s.world = "w";
  s.state = EpisodeState::kTimedOut;
  s.message = "hello";
  s.robots = {{"panda", true, "no command", 1, 2, 3}};
  const EpisodeStatusMsg rs = RoundTrip(s, topics::EpisodeStatus("w"), Qos::kLatched);
  EXPECT_EQ(rs.state, EpisodeState::kTimedOut);
  ASSERT_EQ(rs.robots.size(), 1u);
  EXPECT_EQ(rs.robots[0].reason, "no command");
  EXPECT_EQ(rs.robots[0].torques_clamped, 3u);
}

// Shared memory would hand samples past DDS Security: the two are refused
// together before anything is made.
TEST(Dds, SharedMemoryWithSecurityIsRefused) {
  DdsConfig c = TestDomain();
  c.shared_memory = true;
  c.security_dir = "/nonexistent/keys";
  try {
    Participant p(c);
    ADD_FAILURE() << "a secured participant on shared memory was made";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("shared memory and DDS Security do not go together"),
              std::string::npos)
        << e.what();
  }
}

TEST(Dds, BadConfigurationIsAClearError) {
  DdsConfig c = TestDomain();
  c.config_file = "/nonexistent/cyclone.xml";
  EXPECT_THROW(Participant p(c), Error);
}

// ---------------------------------------------------------------- wire form

JointCommandMsg SomeCommand() {
  JointCommandMsg c;
  c.robot = "panda";
  c.tick = 4242;
  c.seq = 7;
  c.stamp_s = 4.242;
  c.tau_nm = {1.5, -2.25, 0.0, 3.0, -4.0, 5.5, -6.0};
  c.gripper_width_m = 0.04;
  c.gripper_speed_m_s = 0.1;
  c.gripper_force_n = 20.0;
  return c;
}

TEST(WireForm, ACommandSurvivesSerializationFieldByField) {
  const JointCommandMsg sent = SomeCommand();
  const std::vector<uint8_t> bytes = SerializeSample(sent);
  ASSERT_GE(bytes.size(), 4u);
  EXPECT_EQ(bytes[0], 0x00);
  EXPECT_EQ(bytes[1], 0x01) << "little-endian CDR";
  const JointCommandMsg got = DeserializeSample<JointCommandMsg>(bytes.data(), bytes.size());
  EXPECT_EQ(got.robot, sent.robot);
  EXPECT_EQ(got.tick, sent.tick);
  EXPECT_EQ(got.seq, sent.seq);
  EXPECT_EQ(got.stamp_s, sent.stamp_s);
  EXPECT_EQ(got.tau_nm, sent.tau_nm);
  EXPECT_EQ(got.gripper_width_m, sent.gripper_width_m);
  EXPECT_EQ(got.gripper_speed_m_s, sent.gripper_speed_m_s);
  EXPECT_EQ(got.gripper_force_n, sent.gripper_force_n);
}

template <typename Msg>
Msg ThroughTheWire(const Msg& m) {
  const std::vector<uint8_t> bytes = SerializeSample(m);
  return DeserializeSample<Msg>(bytes.data(), bytes.size());
}

// Every field of every type is filled by name on both sides: with a distinct
// value in each, a field that went into another's place would show.
TEST(WireForm, EveryFieldOfEveryTypeArrivesInItsOwnPlace) {
  ClockMsg clock{"w", 11, 12.5, 13.5, 14};
  const ClockMsg c = ThroughTheWire(clock);
  EXPECT_EQ(c.world, "w");
  EXPECT_EQ(c.tick, 11);
  EXPECT_EQ(c.sim_time_s, 12.5);
  EXPECT_EQ(c.real_time_factor, 13.5);
  EXPECT_EQ(c.late_ticks, 14u);

  EpisodeControlMsg control{21, EpisodeAction::kStop, 23};
  const EpisodeControlMsg e = ThroughTheWire(control);
  EXPECT_EQ(e.request_id, 21u);
  EXPECT_EQ(e.action, EpisodeAction::kStop);
  EXPECT_EQ(e.seed, 23u);

  const ImageMsg image = Frame(35, 36, "jpeg", 2);
  EXPECT_EQ(Fields(ThroughTheWire(image)), Fields(image));

  EpisodeStatusMsg status;
  status.world = "w";
  status.last_request_id = 41;
  status.state = EpisodeState::kTimedOut;
  status.episode = 42;
  status.seed = 43;
  status.tick = 44;
  status.time_s = 45.5;
  status.t_max_s = 46.5;
  status.physics_dt_s = 0.001;
  status.control_period_ticks = 47;
  status.success = true;
  status.message = "m";
  RobotHealthMsg h;
  h.robot = "r";
  h.safe_stop = true;
  h.reason = "why";
  h.commands_accepted = 51;
  h.commands_rejected = 52;
  h.torques_clamped = 53;
  h.actuation_latency_median_s = 54.5;
  h.actuation_latency_p99_s = 55.5;
  h.actuation_latency_max_s = 56.5;
  h.states_dropped = 57;
  h.commands_dropped = 58;
  status.robots = {h};
  status.streams = {{"s", 61.5, 62.5, 63.5, 64, 65}};
  const EpisodeStatusMsg st = ThroughTheWire(status);
  EXPECT_EQ(
      std::make_tuple(st.world, st.last_request_id, st.state, st.episode, st.seed, st.tick,
                      st.time_s, st.t_max_s, st.physics_dt_s, st.control_period_ticks, st.success,
                      st.message),
      std::make_tuple(status.world, status.last_request_id, status.state, status.episode,
                      status.seed, status.tick, status.time_s, status.t_max_s, status.physics_dt_s,
                      status.control_period_ticks, status.success, status.message));
  ASSERT_EQ(st.robots.size(), 1u);
  const RobotHealthMsg& g = st.robots[0];
  EXPECT_EQ(
      std::make_tuple(g.robot, g.safe_stop, g.reason, g.commands_accepted, g.commands_rejected,
                      g.torques_clamped, g.actuation_latency_median_s, g.actuation_latency_p99_s,
                      g.actuation_latency_max_s, g.states_dropped, g.commands_dropped),
      std::make_tuple(h.robot, h.safe_stop, h.reason, h.commands_accepted, h.commands_rejected,
                      h.torques_clamped, h.actuation_latency_median_s, h.actuation_latency_p99_s,
                      h.actuation_latency_max_s, h.states_dropped, h.commands_dropped));
  ASSERT_EQ(st.streams.size(), 1u);
  const StreamHealthMsg& sh = st.streams[0];
  EXPECT_EQ(std::make_tuple(sh.stream, sh.latency_median_s, sh.latency_p99_s, sh.latency_max_s,
                            sh.samples, sh.dropped),
            std::make_tuple(std::string("s"), 61.5, 62.5, 63.5, uint64_t{64}, uint64_t{65}));

  ClientHealthMsg client{"w", "c", 71, 72.5, {{"s", 73.5, 74.5, 75.5, 76, 77}}};
  const ClientHealthMsg ch = ThroughTheWire(client);
  EXPECT_EQ(std::make_tuple(ch.world, ch.client, ch.episode, ch.time_s),
            std::make_tuple(client.world, client.client, client.episode, client.time_s));
  ASSERT_EQ(ch.streams.size(), 1u);
  EXPECT_EQ(ch.streams[0].dropped, 77u);
  EXPECT_EQ(ch.streams[0].latency_p99_s, 74.5);

  EvalWorkerMsg worker{"wk", "host", 81, true, 83};
  const EvalWorkerMsg w = ThroughTheWire(worker);
  EXPECT_EQ(
      std::make_tuple(w.worker, w.host, w.heartbeat, w.busy, w.jobs_done),
      std::make_tuple(worker.worker, worker.host, worker.heartbeat, worker.busy, worker.jobs_done));
  EvalJobMsg job{"wk", "co", 91, "{}"};
  const EvalJobMsg j = ThroughTheWire(job);
  EXPECT_EQ(std::make_tuple(j.worker, j.coordinator, j.job_id, j.spec_json),
            std::make_tuple(job.worker, job.coordinator, job.job_id, job.spec_json));
  EvalResultMsg result{"co", "wk", 101, true, "{\"a\":1}", "none"};
  const EvalResultMsg r = ThroughTheWire(result);
  EXPECT_EQ(std::make_tuple(r.coordinator, r.worker, r.job_id, r.ok, r.record_json, r.error),
            std::make_tuple(result.coordinator, result.worker, result.job_id, result.ok,
                            result.record_json, result.error));
}

TEST(WireForm, AWorldDescriptionArrivesWithEachRobotsOwnJoints) {
  WorldDescriptionMsg d;
  d.world = "w";
  d.gravity_m_s2 = {1.5, 2.5, -9.5};
  d.physics_dt_s = 0.002;
  d.control_period_ticks = 3;
  d.command_timeout_s = 0.05;
  d.lockstep = false;
  for (int k = 0; k < 2; ++k) {
    RobotDescriptionMsg r;
    r.robot = "arm_" + std::to_string(k);
    r.model = "m" + std::to_string(k);
    r.base_link = "base" + std::to_string(k);
    r.tool_link = "tool" + std::to_string(k);
    for (int j = 0; j < 6 + k; ++j)
      r.joints.push_back({"j" + std::to_string(10 * k + j), -1.0 - j, 1.0 + j, 2.0 + j, 80.0 + j});
    r.base_position_m = {0.1 * k, 0.2, 0.3};
    r.base_orientation_xyzw = {0, 0, 0.6, 0.8};
    r.gripper_max_width_m = 0.08 + k;
    r.gripper_max_force_n = 70.0 + k;
    r.gripper_max_speed_m_s = 0.2 + k;
    r.urdf_path = "/r" + std::to_string(k) + ".urdf";
    r.urdf = "<robot name=\"m" + std::to_string(k) + "\"/>";
    d.robots.push_back(r);
  }
  d.cameras = {"front", "wrist"};
  d.objects = {"cube", "bin", "peg"};
  d.joints = {"cabinet/drawer_slide"};
  d.cloth_points = {"cloth/c00", "cloth/c10"};
  d.marks = {"line", "circle"};
  const WorldDescriptionMsg e = ThroughTheWire(d);
  EXPECT_EQ(std::make_tuple(e.world, e.gravity_m_s2, e.physics_dt_s, e.control_period_ticks,
                            e.command_timeout_s, e.lockstep, e.cameras, e.objects, e.joints,
                            e.cloth_points, e.marks),
            std::make_tuple(d.world, d.gravity_m_s2, d.physics_dt_s, d.control_period_ticks,
                            d.command_timeout_s, d.lockstep, d.cameras, d.objects, d.joints,
                            d.cloth_points, d.marks));
  ASSERT_EQ(e.robots.size(), 2u);
  for (size_t k = 0; k < 2; ++k) {
    const RobotDescriptionMsg &a = e.robots[k], &b = d.robots[k];
    EXPECT_EQ(std::make_tuple(a.robot, a.model, a.base_link, a.tool_link, a.base_position_m,
                              a.base_orientation_xyzw, a.gripper_max_width_m, a.gripper_max_force_n,
                              a.gripper_max_speed_m_s, a.urdf_path, a.urdf),
              std::make_tuple(b.robot, b.model, b.base_link, b.tool_link, b.base_position_m,
                              b.base_orientation_xyzw, b.gripper_max_width_m, b.gripper_max_force_n,
                              b.gripper_max_speed_m_s, b.urdf_path, b.urdf));
    ASSERT_EQ(a.joints.size(), b.joints.size());
    for (size_t j = 0; j < a.joints.size(); ++j)
      EXPECT_EQ(std::make_tuple(a.joints[j].name, a.joints[j].lower_rad, a.joints[j].upper_rad,
                                a.joints[j].velocity_rad_s, a.joints[j].effort_nm),
                std::make_tuple(b.joints[j].name, b.joints[j].lower_rad, b.joints[j].upper_rad,
                                b.joints[j].velocity_rad_s, b.joints[j].effort_nm));
  }
}

// Every prefix of a valid sample is refused with the type's name: no length
// field may lead the reader past the bytes it was given.
TEST(WireForm, EveryTruncationOfASampleIsRefused) {
  const std::vector<uint8_t> bytes = SerializeSample(SomeCommand());
  for (size_t n = 0; n < bytes.size(); ++n) {
    try {
      DeserializeSample<JointCommandMsg>(bytes.data(), n);
      ADD_FAILURE() << "a " << n << "-byte prefix of " << bytes.size() << " bytes was accepted";
    } catch (const Error& e) {
      EXPECT_NE(std::string(e.what()).find("JointCommand_"), std::string::npos) << e.what();
    }
  }
}

std::string DecodeError(const std::vector<uint8_t>& bytes) {
  try {
    DeserializeSample<JointCommandMsg>(bytes.data(), bytes.size());
  } catch (const Error& e) {
    return e.what();
  }
  return "accepted";
}

TEST(WireForm, AStringLengthPastTheEndIsRefused) {
  std::vector<uint8_t> bytes = SerializeSample(SomeCommand());
  // The body starts with the robot name's length (uint32, little-endian).
  bytes[4] = 0xff;
  bytes[5] = 0xff;
  EXPECT_NE(DecodeError(bytes).find("not a valid sample"), std::string::npos) << DecodeError(bytes);
}

TEST(WireForm, AnUnknownEncapsulationIsRefused) {
  std::vector<uint8_t> bytes = SerializeSample(SomeCommand());
  bytes[1] = 0x02;  // parameter-list CDR: not how this type travels
  EXPECT_NE(DecodeError(bytes).find("encapsulation 0x2"), std::string::npos) << DecodeError(bytes);
}

// A big-endian writer's sample reads the same: the reader swaps.
TEST(WireForm, ABigEndianSampleReadsTheSame) {
  std::vector<uint8_t> bytes = SerializeSample(SomeCommand());
  // Swap the little-endian body to big-endian by hand for the fields of
  // JointCommand_: string robot (u32 length + chars + padding), int64 tick,
  // uint64 seq, double stamp, sequence<double> tau (u32 length, padding,
  // doubles), then three doubles.
  std::vector<uint8_t> be(bytes.begin(), bytes.begin() + 4);
  be[1] = 0x00;
  size_t i = 4;
  auto swap = [&](size_t width) {
    for (size_t k = 0; k < width; ++k) be.push_back(bytes[i + width - 1 - k]);
    i += width;
  };
  auto copy = [&](size_t n) {
    be.insert(be.end(), bytes.begin() + static_cast<long>(i),
              bytes.begin() + static_cast<long>(i + n));
    i += n;
  };
  auto align = [&](size_t a) {
    while ((i - 4) % a != 0) copy(1);
  };
  swap(4);
  copy(6);  // "panda" and its terminating zero
  align(8);
  swap(8);
  swap(8);
  swap(8);
  swap(4);
  align(8);
  for (int k = 0; k < 7; ++k) swap(8);
  for (int k = 0; k < 3; ++k) swap(8);
  ASSERT_EQ(i, bytes.size());
  const JointCommandMsg got = DeserializeSample<JointCommandMsg>(be.data(), be.size());
  EXPECT_EQ(got.robot, "panda");
  EXPECT_EQ(got.tick, 4242);
  EXPECT_EQ(got.tau_nm, SomeCommand().tau_nm);
}

// SomeCommand() laid out as XCDR2 (8-byte members aligned to 4, DDS-XTypes
// 7.4.1.1) in either byte order, written field by field.
std::vector<uint8_t> SomeCommandAsXcdr2(bool big_endian) {
  const JointCommandMsg c = SomeCommand();
  std::vector<uint8_t> out = {0x00, static_cast<uint8_t>(big_endian ? 0x06 : 0x07), 0x00, 0x00};
  auto put = [&](const void* p, size_t width) {
    const auto* b = static_cast<const uint8_t*>(p);
    for (size_t k = 0; k < width; ++k) out.push_back(b[big_endian ? width - 1 - k : k]);
  };
  auto align4 = [&] {
    while ((out.size() - 4) % 4 != 0) out.push_back(0);
  };
  const uint32_t name_length = static_cast<uint32_t>(c.robot.size() + 1);
  put(&name_length, 4);
  out.insert(out.end(), c.robot.begin(), c.robot.end());
  out.push_back(0);
  align4();
  put(&c.tick, 8);
  put(&c.seq, 8);
  put(&c.stamp_s, 8);
  const uint32_t n = static_cast<uint32_t>(c.tau_nm.size());
  put(&n, 4);
  for (double t : c.tau_nm) put(&t, 8);
  put(&c.gripper_width_m, 8);
  put(&c.gripper_speed_m_s, 8);
  put(&c.gripper_force_n, 8);
  return out;
}

TEST(WireForm, AnXcdr2LittleEndianSampleReadsTheSame) {
  const std::vector<uint8_t> bytes = SomeCommandAsXcdr2(/*big_endian=*/false);
  const JointCommandMsg got = DeserializeSample<JointCommandMsg>(bytes.data(), bytes.size());
  EXPECT_EQ(got.robot, "panda");
  EXPECT_EQ(got.tick, 4242);
  EXPECT_EQ(got.seq, 7u);
  EXPECT_EQ(got.stamp_s, 4.242);
  EXPECT_EQ(got.tau_nm, SomeCommand().tau_nm);
  EXPECT_EQ(got.gripper_width_m, 0.04);
  EXPECT_EQ(got.gripper_speed_m_s, SomeCommand().gripper_speed_m_s);
  EXPECT_EQ(got.gripper_force_n, SomeCommand().gripper_force_n);
}

TEST(WireForm, EveryTruncationOfAnXcdr2SampleIsRefused) {
  const std::vector<uint8_t> bytes = SomeCommandAsXcdr2(/*big_endian=*/false);
  for (size_t n = 0; n < bytes.size(); ++n)
    EXPECT_NE(DecodeError({bytes.begin(), bytes.begin() + static_cast<long>(n)}), "accepted")
        << "a " << n << "-byte prefix of " << bytes.size() << " bytes";
}

// Cyclone 0.10.2 checks XCDR2 8-byte data for 4 bytes of room per value (its
// alignment) and then byte-swaps all 8: a big-endian sample cut inside its
// last double (or its sequence of doubles) is swapped past its end (the heap
// corruption that fuzz/joint_command_fuzzer found; valgrind shows the write
// inside dds_stream_normalize_data). The decoder refuses the form with a
// reason instead of handing it to Cyclone.
TEST(WireForm, AnXcdr2BigEndianSampleIsRefusedBeforeCycloneSwapsIt) {
  const std::vector<uint8_t> bytes = SomeCommandAsXcdr2(/*big_endian=*/true);
  const std::string error = DecodeError(bytes);
  EXPECT_NE(error.find("JointCommand_"), std::string::npos) << error;
  EXPECT_NE(error.find("XCDR2 big-endian"), std::string::npos) << error;
}

}  // namespace
}  // namespace sail::protocol
