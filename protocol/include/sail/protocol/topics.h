// Topic names of the contract. ROS 2 maps its topic /a/b to DDS "rt/a/b".
#pragma once

#include <string>

namespace sail::protocol::topics {

inline std::string Clock(const std::string& world) { return "rt/" + world + "/clock"; }
inline std::string ObjectStates(const std::string& world) {
  return "rt/" + world + "/object_states";
}
inline std::string EpisodeControl(const std::string& world) {
  return "rt/" + world + "/episode_control";
}
inline std::string WorldDescription(const std::string& world) {
  return "rt/" + world + "/description";
}
// ROS 2 layouts (`sail server --ros`): the ROS sim-time clock and a camera's
// raw frames as ROS image tools expect them.
inline std::string RosClock() { return "rt/clock"; }
// --ros camera streams in the layout ROS camera drivers use (image_transport
// finds each image's camera_info beside it): colour and depth of a camera.
inline std::string RosImage(const std::string& world, const std::string& camera) {
  return "rt/" + world + "/" + camera + "/color/image_raw";
}
inline std::string RosCameraInfo(const std::string& world, const std::string& camera) {
  return "rt/" + world + "/" + camera + "/color/camera_info";
}
inline std::string RosDepthImage(const std::string& world, const std::string& camera) {
  return "rt/" + world + "/" + camera + "/depth/image_raw";
}
inline std::string RosDepthCameraInfo(const std::string& world, const std::string& camera) {
  return "rt/" + world + "/" + camera + "/depth/camera_info";
}
inline std::string EpisodeStatus(const std::string& world) {
  return "rt/" + world + "/episode_status";
}
inline std::string ClientHealth(const std::string& world) {
  return "rt/" + world + "/client_health";
}
inline std::string Image(const std::string& world, const std::string& camera) {
  return "rt/" + world + "/" + camera + "/image";
}
// The same frames as fixed-size samples, for zero-copy readers on the
// server's host (protocol::ImageChunkWire; cameras up to 640x480).
inline std::string ImageChunk(const std::string& world, const std::string& camera) {
  return "rt/" + world + "/" + camera + "/image_chunk";
}
inline std::string Depth(const std::string& world, const std::string& camera) {
  return "rt/" + world + "/" + camera + "/depth";
}
inline std::string CameraInfo(const std::string& world, const std::string& camera) {
  return "rt/" + world + "/" + camera + "/camera_info";
}
inline std::string RobotState(const std::string& world, const std::string& robot) {
  return "rt/" + world + "/" + robot + "/state";
}
inline std::string JointCommand(const std::string& world, const std::string& robot) {
  return "rt/" + world + "/" + robot + "/joint_command";
}

// Evaluation workers and their coordinator (no world: one channel per domain).
inline std::string EvalWorkers() { return "rt/sail_eval/workers"; }
inline std::string EvalJobs() { return "rt/sail_eval/jobs"; }
inline std::string EvalResults() { return "rt/sail_eval/results"; }

}  // namespace sail::protocol::topics
