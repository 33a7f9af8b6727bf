// The server's clock and frames in ROS 2's layouts (rosgraph_msgs/msg/Clock,
// sensor_msgs/msg/Image, sensor_msgs/msg/CameraInfo) for `sail server --ros`.
#pragma once

#include <cmath>
#include <cstring>
#include <limits>
#include <string>

#include "sail/common/check.h"
#include "sail/protocol/messages.h"

namespace sail::protocol {

// A non-negative time in seconds as ROS's sec + nanosec (nanosec < 1e9).
inline void ToRosTime(double t_s, int32_t* sec, uint32_t* nanosec) {
  SAIL_THROW_UNLESS(std::isfinite(t_s) && t_s >= 0.0 && t_s < 2147483647.0,
                    "ROS time: " << t_s << " s is not a time ROS can stamp");
  double whole = std::floor(t_s);
  double ns = std::round((t_s - whole) * 1e9);
  if (ns >= 1e9) {
    whole += 1.0;
    ns -= 1e9;
  }
  *sec = static_cast<int32_t>(whole);
  *nanosec = static_cast<uint32_t>(ns);
}

inline RosClockMsg ToRosClock(const ClockMsg& c) {
  RosClockMsg r;
  ToRosTime(c.sim_time_s, &r.sec, &r.nanosec);
  return r;
}

// A raw frame (row-major, top row first) as sensor_msgs/msg/Image, stamped
// at its capture, in frame `frame_id`. Precondition: `encoding` with
// width * height * `bytes_per_pixel` bytes.
inline RosImageMsg ToRosRawImage(const ImageMsg& m, const std::string& frame_id,
                                 const std::string& encoding, uint32_t bytes_per_pixel) {
  SAIL_THROW_UNLESS(m.encoding == encoding, "ROS image: camera '"
                                                << m.camera << "' frames are " << m.encoding
                                                << ", this sensor_msgs/Image stream takes raw "
                                                << encoding << " only");
  SAIL_THROW_UNLESS(m.data.size() == static_cast<size_t>(m.width) * m.height * bytes_per_pixel,
                    "ROS image: camera '" << m.camera << "' frame has " << m.data.size()
                                          << " bytes for " << m.width << "x" << m.height << " "
                                          << encoding);
  RosImageMsg r;
  ToRosTime(m.stamp_s, &r.sec, &r.nanosec);
  r.frame_id = frame_id;
  r.height = m.height;
  r.width = m.width;
  r.encoding = encoding;
  r.is_bigendian = 0;  // the host's byte order; sail-sim runs on little-endian hosts
  r.step = m.width * bytes_per_pixel;
  r.data = m.data;
  return r;
}

// An rgb8 frame as sensor_msgs/msg/Image (the compressed encodings have no
// such layout).
inline RosImageMsg ToRosImage(const ImageMsg& m, const std::string& frame_id) {
  return ToRosRawImage(m, frame_id, "rgb8", 3);
}

// A depth frame (32FC1, metres along the optical axis) as
// sensor_msgs/msg/Image in REP 118's form: a pixel where nothing was hit
// (the renderer writes the far plane, `far_m`, there) becomes +Inf.
inline RosImageMsg ToRosDepthImage(const ImageMsg& m, double far_m, const std::string& frame_id) {
  SAIL_THROW_UNLESS(std::isfinite(far_m) && far_m > 0.0,
                    "ROS depth image: far plane " << far_m << " m is not a positive distance");
  RosImageMsg r = ToRosRawImage(m, frame_id, "32FC1", sizeof(float));
  const float far = static_cast<float>(far_m), inf = std::numeric_limits<float>::infinity();
  for (size_t i = 0; i + sizeof(float) <= r.data.size(); i += sizeof(float)) {
    float z;
    std::memcpy(&z, &r.data[i], sizeof z);
    if (z >= far) std::memcpy(&r.data[i], &inf, sizeof z);
  }
  return r;
}

// A camera's intrinsics as sensor_msgs/msg/CameraInfo, stamped at the
// capture, in frame `frame_id` (the optical frame: z forward, x right, y
// down). The renderer's pinhole has no distortion: plumb_bob with zero
// coefficients, R the identity, P = [K | 0]; no binning, the whole image.
// The principal point moves by half a pixel: CameraInfoMsg's pixel u covers
// [u, u + 1) (server/renderer.h), ROS's and OpenCV's is centred on u.
inline RosCameraInfoMsg ToRosCameraInfo(const CameraInfoMsg& c, const std::string& frame_id) {
  SAIL_THROW_UNLESS(c.width > 0 && c.height > 0 && std::isfinite(c.fx) && std::isfinite(c.fy) &&
                        c.fx > 0.0 && c.fy > 0.0 && std::isfinite(c.cx) && std::isfinite(c.cy),
                    "ROS camera info: camera '" << c.camera << "' has no valid intrinsics ("
                                                << c.width << "x" << c.height << ", fx " << c.fx
                                                << ", fy " << c.fy << ")");
  RosCameraInfoMsg r;
  ToRosTime(c.stamp_s, &r.sec, &r.nanosec);
  r.frame_id = frame_id;
  r.height = c.height;
  r.width = c.width;
  r.distortion_model = "plumb_bob";
  r.d.assign(5, 0.0);
  const double cx = c.cx - 0.5, cy = c.cy - 0.5;
  r.k = {c.fx, 0.0, cx, 0.0, c.fy, cy, 0.0, 0.0, 1.0};
  r.r = {1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0};
  r.p = {c.fx, 0.0, cx, 0.0, 0.0, c.fy, cy, 0.0, 0.0, 0.0, 1.0, 0.0};
  return r;
}

}  // namespace sail::protocol
