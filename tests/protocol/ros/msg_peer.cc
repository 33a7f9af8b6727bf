// A foreign client of the topic contract, built only from generated types:
// with the types idlc makes of protocol/ros/sail_msgs/msg (what a ROS 2 node
// gets from the shipped .msg files) or of protocol/idl/sail_msgs.idl (the
// server's), and nothing of sail-sim's own code. It reads its Cyclone
// configuration from CYCLONEDDS_URI, as any Cyclone or ROS 2 program does.
// Unlike the product (where only protocol/src includes DDS headers), this is
// a stand-in for someone else's program, so it uses Cyclone's C API directly.
//
// usage: sail_msg_peer_* types
//          prints "<Type> <hex of its XTypes type information>" per type
//        sail_msg_peer_* listen <domain> <type> <topic> <timeout_s>
//          type: RobotState, Clock, Image, ImageChunk, rosgraph_msgs/Clock,
//          sensor_msgs/Image
//          or sensor_msgs/CameraInfo
//          takes one sample (best effort, like ROS 2's sensor-data QoS) and
//          prints its fields, one "name value" per line
#include <dds/dds.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <thread>

#include "sail_msgs.h"

namespace {

struct Type {
  const char* name;
  const dds_topic_descriptor_t* desc;
};

const Type kTypes[] = {
    {"Clock", &sail_msgs_msg_dds__Clock__desc},
    {"RobotState", &sail_msgs_msg_dds__RobotState__desc},
    {"JointCommand", &sail_msgs_msg_dds__JointCommand__desc},
    {"ObjectState", &sail_msgs_msg_dds__ObjectState__desc},
    {"ArticulatedJoint", &sail_msgs_msg_dds__ArticulatedJoint__desc},
    {"ClothPoint", &sail_msgs_msg_dds__ClothPoint__desc},
    {"Mark", &sail_msgs_msg_dds__Mark__desc},
    {"ObjectStates", &sail_msgs_msg_dds__ObjectStates__desc},
    {"EpisodeControl", &sail_msgs_msg_dds__EpisodeControl__desc},
    {"Image", &sail_msgs_msg_dds__Image__desc},
    {"ImageChunk", &sail_msgs_msg_dds__ImageChunk__desc},
    {"CameraInfo", &sail_msgs_msg_dds__CameraInfo__desc},
    {"RobotHealth", &sail_msgs_msg_dds__RobotHealth__desc},
    {"StreamHealth", &sail_msgs_msg_dds__StreamHealth__desc},
    {"EpisodeStatus", &sail_msgs_msg_dds__EpisodeStatus__desc},
    {"ClientHealth", &sail_msgs_msg_dds__ClientHealth__desc},
    {"JointDescription", &sail_msgs_msg_dds__JointDescription__desc},
    {"RobotDescription", &sail_msgs_msg_dds__RobotDescription__desc},
    {"WorldDescription", &sail_msgs_msg_dds__WorldDescription__desc},
    {"builtin_interfaces/Time", &builtin_interfaces_msg_dds__Time__desc},
    {"std_msgs/Header", &std_msgs_msg_dds__Header__desc},
    {"rosgraph_msgs/Clock", &rosgraph_msgs_msg_dds__Clock__desc},
    {"sensor_msgs/Image", &sensor_msgs_msg_dds__Image__desc},
    {"sensor_msgs/RegionOfInterest", &sensor_msgs_msg_dds__RegionOfInterest__desc},
    {"sensor_msgs/CameraInfo", &sensor_msgs_msg_dds__CameraInfo__desc},
};

int PrintTypes() {
  for (const Type& t : kTypes) {
    std::printf("%s %u %s ", t.name, t.desc->m_nkeys, t.desc->m_typename);
    for (uint32_t i = 0; i < t.desc->type_information.sz; ++i)
      std::printf("%02x", t.desc->type_information.data[i]);
    std::printf("\n");
  }
  return 0;
}

void Print(const sail_msgs_msg_dds__RobotState_& s) {
  std::printf("robot %s\ntick %lld\nstamp_s %.17g\n", s.robot, static_cast<long long>(s.tick),
              s.stamp_s);
  for (uint32_t i = 0; i < s.q_rad._length; ++i) std::printf("q_rad %.17g\n", s.q_rad._buffer[i]);
  std::printf("ee_position_m %.17g %.17g %.17g\n", s.ee_position_m[0], s.ee_position_m[1],
              s.ee_position_m[2]);
  std::printf("gripper_width_m %.17g\nsafe_stop %d\n", s.gripper_width_m, s.safe_stop ? 1 : 0);
}

void Print(const sail_msgs_msg_dds__Clock_& c) {
  std::printf("world %s\ntick %lld\nsim_time_s %.17g\n", c.world, static_cast<long long>(c.tick),
              c.sim_time_s);
}

void Print(const sail_msgs_msg_dds__Image_& m) {
  unsigned long sum = 0;
  for (uint32_t i = 0; i < m.data._length; ++i) sum += m.data._buffer[i];
  std::printf("camera %s\nwidth %u\nheight %u\nencoding %s\nbytes %u\nbyte_sum %lu\n", m.camera,
              m.width, m.height, m.encoding, m.data._length, sum);
}

// A name in a NUL-terminated octet array, up to its NUL or its end.
template <size_t N>
std::string Name(const uint8_t (&name)[N]) {
  const char* s = reinterpret_cast<const char*>(name);
  return std::string(s, strnlen(s, N));
}

// The frame is data's first `size` bytes.
void Print(const sail_msgs_msg_dds__ImageChunk_& m) {
  unsigned long sum = 0;
  for (uint32_t i = 0; i < m.size && i < sizeof m.data; ++i) sum += m.data[i];
  std::printf("camera %s\nwidth %u\nheight %u\nencoding %s\nbytes %u\nbyte_sum %lu\n",
              Name(m.camera).c_str(), m.width, m.height, Name(m.encoding).c_str(), m.size, sum);
}

void Print(const rosgraph_msgs_msg_dds__Clock_& c) {
  std::printf("sec %d\nnanosec %u\n", c.clock.sec, c.clock.nanosec);
}

void Print(const sensor_msgs_msg_dds__Image_& m) {
  unsigned long sum = 0;
  for (uint32_t i = 0; i < m.data._length; ++i) sum += m.data._buffer[i];
  std::printf(
      "sec %d\nnanosec %u\nframe_id %s\nwidth %u\nheight %u\nencoding %s\nstep %u\n"
      "bytes %u\nbyte_sum %lu\n",
      m.header.stamp.sec, m.header.stamp.nanosec, m.header.frame_id, m.width, m.height, m.encoding,
      m.step, m.data._length, sum);
  if (std::string(m.encoding) == "32FC1" && !m.is_bigendian) {
    // Depth in metres: each pixel, +Inf written as "inf".
    for (uint32_t i = 0; i + 4 <= m.data._length; i += 4) {
      float z;
      std::memcpy(&z, m.data._buffer + i, sizeof z);
      std::printf("depth %g\n", static_cast<double>(z));
    }
  }
}

void Print(const sensor_msgs_msg_dds__CameraInfo_& m) {
  std::printf("sec %d\nnanosec %u\nframe_id %s\nwidth %u\nheight %u\ndistortion_model %s\nd",
              m.header.stamp.sec, m.header.stamp.nanosec, m.header.frame_id, m.width, m.height,
              m.distortion_model);
  for (uint32_t i = 0; i < m.d._length; ++i) std::printf(" %g", m.d._buffer[i]);
  std::printf("\nk");
  for (const double v : m.k) std::printf(" %g", v);
  std::printf("\nr");
  for (const double v : m.r) std::printf(" %g", v);
  std::printf("\np");
  for (const double v : m.p) std::printf(" %g", v);
  std::printf("\nbinning %u %u\nroi %u %u %u %u %d\n", m.binning_x, m.binning_y, m.roi.x_offset,
              m.roi.y_offset, m.roi.height, m.roi.width, m.roi.do_rectify ? 1 : 0);
}

template <typename T>
int Listen(dds_entity_t participant, const dds_topic_descriptor_t* desc, const char* topic_name,
           double timeout_s) {
  const dds_entity_t topic = dds_create_topic(participant, desc, topic_name, nullptr, nullptr);
  if (topic < 0) {
    std::fprintf(stderr, "create topic: %s\n", dds_strretcode(topic));
    return 1;
  }
  dds_qos_t* qos = dds_create_qos();
  dds_qset_reliability(qos, DDS_RELIABILITY_BEST_EFFORT, 0);
  dds_qset_history(qos, DDS_HISTORY_KEEP_LAST, 1);
  const dds_entity_t reader = dds_create_reader(participant, topic, qos, nullptr);
  dds_delete_qos(qos);
  if (reader < 0) {
    std::fprintf(stderr, "create reader: %s\n", dds_strretcode(reader));
    return 1;
  }
  std::printf("listening\n");
  std::fflush(stdout);
  const auto until = std::chrono::steady_clock::now() + std::chrono::duration<double>(timeout_s);
  while (std::chrono::steady_clock::now() < until) {
    void* samples[1] = {nullptr};
    dds_sample_info_t info[1];
    const dds_return_t n = dds_take(reader, samples, info, 1, 1);
    if (n > 0 && info[0].valid_data) {
      Print(*static_cast<const T*>(samples[0]));
      dds_return_loan(reader, samples, n);
      return 0;
    }
    if (n > 0) dds_return_loan(reader, samples, n);
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  std::fprintf(stderr, "no sample on %s within %g s\n", topic_name, timeout_s);
  return 3;
}

}  // namespace

int main(int argc, char** argv) {
  const std::string mode = argc > 1 ? argv[1] : "";
  if (mode == "types" && argc == 2) return PrintTypes();
  if (mode != "listen" || argc != 6) {
    std::fprintf(stderr, "usage: %s types | listen <domain> <type> <topic> <timeout_s>\n", argv[0]);
    return 2;
  }
  const dds_entity_t participant =
      dds_create_participant(static_cast<dds_domainid_t>(std::atoi(argv[2])), nullptr, nullptr);
  if (participant < 0) {
    std::fprintf(stderr, "create participant: %s\n", dds_strretcode(participant));
    return 1;
  }
  const std::string type = argv[3];
  const double timeout_s = std::atof(argv[5]);
  int rc = 2;
  if (type == "RobotState")
    rc = Listen<sail_msgs_msg_dds__RobotState_>(participant, &sail_msgs_msg_dds__RobotState__desc,
                                                argv[4], timeout_s);
  else if (type == "Clock")
    rc = Listen<sail_msgs_msg_dds__Clock_>(participant, &sail_msgs_msg_dds__Clock__desc, argv[4],
                                           timeout_s);
  else if (type == "Image")
    rc = Listen<sail_msgs_msg_dds__Image_>(participant, &sail_msgs_msg_dds__Image__desc, argv[4],
                                           timeout_s);
  else if (type == "ImageChunk")
    rc = Listen<sail_msgs_msg_dds__ImageChunk_>(participant, &sail_msgs_msg_dds__ImageChunk__desc,
                                                argv[4], timeout_s);
  else if (type == "rosgraph_msgs/Clock")
    rc = Listen<rosgraph_msgs_msg_dds__Clock_>(participant, &rosgraph_msgs_msg_dds__Clock__desc,
                                               argv[4], timeout_s);
  else if (type == "sensor_msgs/Image")
    rc = Listen<sensor_msgs_msg_dds__Image_>(participant, &sensor_msgs_msg_dds__Image__desc,
                                             argv[4], timeout_s);
  else if (type == "sensor_msgs/CameraInfo")
    rc = Listen<sensor_msgs_msg_dds__CameraInfo_>(
        participant, &sensor_msgs_msg_dds__CameraInfo__desc, argv[4], timeout_s);
  else
    std::fprintf(stderr, "unknown type '%s'\n", type.c_str());
  dds_delete(participant);
  return rc;
}
