// The topic contract as plain C++ structs (one per IDL type in
// protocol/idl/sail_msgs.idl). Nothing here includes DDS.
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "sail/common/latency_stats.h"

namespace sail::protocol {

struct ClockMsg {
  std::string world;
  int64_t tick = 0;
  double sim_time_s = 0.0;
  double real_time_factor = 0.0;
  uint64_t late_ticks = 0;
};

struct RobotStateMsg {
  std::string robot;
  uint32_t episode = 0;  // counts resets: states of an earlier episode are stale
  int64_t tick = 0;      // the tick whose command this state asks for
  double stamp_s = 0.0;
  std::vector<double> q_rad, qd_rad_s, tau_nm;
  std::array<double, 3> ee_position_m{};
  std::array<double, 4> ee_orientation_xyzw{0, 0, 0, 1};
  std::array<double, 6> ee_twist{};
  double gripper_width_m = 0.0;
  double gripper_setpoint_m = 0.0;
  bool safe_stop = false;
};

struct JointCommandMsg {
  std::string robot;
  int64_t tick = 0;
  uint64_t seq = 0;
  double stamp_s = 0.0;
  std::vector<double> tau_nm;
  double gripper_width_m = 0.0;
  double gripper_speed_m_s = 0.1;
  double gripper_force_n = 20.0;
};

struct ObjectStateMsg {
  std::string name;
  std::array<double, 3> position_m{};
  std::array<double, 4> orientation_xyzw{0, 0, 0, 1};
  std::array<double, 6> twist{};
};

struct ArticulatedJointMsg {
  std::string name;       // "<articulation>/<joint>"
  double position = 0.0;  // m or rad
  double velocity = 0.0;  // m/s or rad/s
};

struct ClothPointMsg {
  std::string name;  // "<cloth>/<corner>"
  std::array<double, 3> position_m{};
  std::array<double, 3> velocity_m_s{};
};

struct MarkMsg {
  std::string name;
  std::array<double, 3> start_m{}, end_m{};  // world
  double width_m = 0.0;
  double remaining = 0.0;  // fraction still marked, [0, 1]
};

struct ObjectStatesMsg {
  int64_t tick = 0;
  double stamp_s = 0.0;
  std::vector<ObjectStateMsg> objects;
  std::vector<ArticulatedJointMsg> joints;  // empty in a world without articulations
  std::vector<ClothPointMsg> cloth_points;  // empty in a world without cloth
  std::vector<MarkMsg> marks;               // empty in a world without marks
};

struct ImageMsg {
  std::string camera;
  uint32_t episode = 0;
  int64_t tick = 0;
  double stamp_s = 0.0;
  uint64_t seq = 0;
  uint32_t width = 0, height = 0;
  std::string encoding = "rgb8";
  std::vector<uint8_t> data;
};

struct CameraInfoMsg {
  std::string camera;
  int64_t tick = 0;
  double stamp_s = 0.0;
  uint32_t width = 0, height = 0;
  double fx = 0, fy = 0, cx = 0, cy = 0, near_m = 0, far_m = 0;
  std::array<double, 3> position_m{};
  std::array<double, 4> orientation_xyzw{0, 0, 0, 1};
  std::string attached_to;
};

enum class EpisodeAction : uint8_t { kReset = 0, kStart = 1, kStop = 2 };

struct EpisodeControlMsg {
  uint64_t request_id = 0;
  EpisodeAction action = EpisodeAction::kReset;
  uint64_t seed = 0;
};

enum class EpisodeState : uint8_t {
  kIdle = 0,
  kRunning = 1,
  kStopped = 2,
  kSucceeded = 3,
  kTimedOut = 4
};

struct RobotHealthMsg {
  std::string robot;
  bool safe_stop = false;
  std::string reason;
  uint64_t commands_accepted = 0;
  uint64_t commands_rejected = 0;
  uint64_t torques_clamped = 0;
  // See the IDL: sensing-to-actuation latency over recent commands, and
  // samples lost to injected drops.
  double actuation_latency_median_s = 0.0;
  double actuation_latency_p99_s = 0.0;
  double actuation_latency_max_s = 0.0;
  uint64_t states_dropped = 0;
  uint64_t commands_dropped = 0;
};

// See the IDL (StreamHealth_): one stream's measured latency and losses.
struct StreamHealthMsg {
  std::string stream;
  double latency_median_s = 0.0;
  double latency_p99_s = 0.0;
  double latency_max_s = 0.0;
  uint64_t samples = 0;
  uint64_t dropped = 0;
};

inline StreamHealthMsg ToStreamHealth(std::string stream, const LatencySummary& s) {
  return {std::move(stream), s.median_s, s.p99_s, s.max_s, s.samples, s.dropped};
}

struct EpisodeStatusMsg {
  std::string world;
  uint64_t last_request_id = 0;
  EpisodeState state = EpisodeState::kIdle;
  uint32_t episode = 0;
  uint64_t seed = 0;
  int64_t tick = 0;
  double time_s = 0.0;
  double t_max_s = 0.0;
  // The world's clock: sim seconds per tick, and ticks per control period.
  double physics_dt_s = 0.0;
  int32_t control_period_ticks = 0;
  bool success = false;
  std::string message;
  std::vector<RobotHealthMsg> robots;
  std::vector<StreamHealthMsg> streams;
};

struct ClientHealthMsg {
  std::string world;
  std::string client;
  uint32_t episode = 0;
  double time_s = 0.0;
  std::vector<StreamHealthMsg> streams;
};

// Evaluation workers and their coordinator (protocol/idl/sail_msgs.idl).
// A world's latched description (the IDL's WorldDescription_).
struct JointDescriptionMsg {
  std::string name;
  double lower_rad = 0.0, upper_rad = 0.0;
  double velocity_rad_s = 0.0;
  double effort_nm = 0.0;
};

struct RobotDescriptionMsg {
  std::string robot;
  std::string model;
  std::string base_link, tool_link;
  std::vector<JointDescriptionMsg> joints;
  std::array<double, 3> base_position_m{};
  std::array<double, 4> base_orientation_xyzw{0, 0, 0, 1};
  double gripper_max_width_m = 0.0;
  double gripper_max_force_n = 0.0;
  double gripper_max_speed_m_s = 0.0;
  std::string urdf_path;
  std::string urdf;
};

struct WorldDescriptionMsg {
  std::string world;
  std::array<double, 3> gravity_m_s2{};
  double physics_dt_s = 0.0;
  int32_t control_period_ticks = 0;
  double command_timeout_s = 0.0;
  bool lockstep = true;
  std::vector<RobotDescriptionMsg> robots;
  std::vector<std::string> cameras;
  std::vector<std::string> objects;
  std::vector<std::string> joints;        // "<articulation>/<joint>", as in ObjectStatesMsg::joints
  std::vector<std::string> cloth_points;  // as in ObjectStatesMsg::cloth_points
  std::vector<std::string> marks;         // as in ObjectStatesMsg::marks
};

// ROS 2's rosgraph_msgs/msg/Clock, sensor_msgs/msg/Image and
// sensor_msgs/msg/CameraInfo (the IDL's modules of those names), flattened:
// sec + nanosec is the stamp.
struct RosClockMsg {
  int32_t sec = 0;
  uint32_t nanosec = 0;
};

struct RosImageMsg {
  int32_t sec = 0;  // header.stamp
  uint32_t nanosec = 0;
  std::string frame_id;  // header.frame_id
  uint32_t height = 0, width = 0;
  std::string encoding;
  uint8_t is_bigendian = 0;
  uint32_t step = 0;  // bytes per row
  std::vector<uint8_t> data;
};

struct RosCameraInfoMsg {
  int32_t sec = 0;  // header.stamp
  uint32_t nanosec = 0;
  std::string frame_id;  // header.frame_id
  uint32_t height = 0, width = 0;
  std::string distortion_model;
  std::vector<double> d;
  std::array<double, 9> k{};   // row-major 3x3 camera matrix
  std::array<double, 9> r{};   // rectification rotation
  std::array<double, 12> p{};  // row-major 3x4 projection
  uint32_t binning_x = 0, binning_y = 0;
  struct RegionOfInterest {  // all 0: the whole image
    uint32_t x_offset = 0, y_offset = 0, height = 0, width = 0;
    bool do_rectify = false;
  } roi;
};

struct EvalWorkerMsg {
  std::string worker, host;
  uint64_t heartbeat = 0;
  bool busy = false;
  uint64_t jobs_done = 0;
};

struct EvalJobMsg {
  std::string worker, coordinator;
  uint64_t job_id = 0;
  std::string spec_json;
};

struct EvalResultMsg {
  std::string coordinator, worker;
  uint64_t job_id = 0;
  bool ok = false;
  std::string record_json, error;
};

// The entry for `stream`, or null.
inline const StreamHealthMsg* FindStream(const std::vector<StreamHealthMsg>& streams,
                                         const std::string& stream) {
  for (const auto& s : streams)
    if (s.stream == stream) return &s;
  return nullptr;
}

const char* ToString(EpisodeState state);

}  // namespace sail::protocol
