// The server's clock and frames in ROS 2's layouts (rosgraph_msgs/msg/Clock,
// sensor_msgs/msg/Image) for `sail server --ros`.
#pragma once

#include <cmath>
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

// An rgb8 frame (row-major, top row first) as sensor_msgs/msg/Image,
// stamped at its capture, in frame `frame_id`. Precondition: rgb8 with
// width * height * 3 bytes (the compressed encodings have no such layout).
inline RosImageMsg ToRosImage(const ImageMsg& m, const std::string& frame_id) {
  SAIL_THROW_UNLESS(m.encoding == "rgb8", "ROS image: camera '"
                                              << m.camera << "' frames are " << m.encoding
                                              << ", sensor_msgs/Image takes raw rgb8 only");
  SAIL_THROW_UNLESS(m.data.size() == static_cast<size_t>(m.width) * m.height * 3,
                    "ROS image: camera '" << m.camera << "' frame has " << m.data.size()
                                          << " bytes for " << m.width << "x" << m.height
                                          << " rgb8");
  RosImageMsg r;
  ToRosTime(m.stamp_s, &r.sec, &r.nanosec);
  r.frame_id = frame_id;
  r.height = m.height;
  r.width = m.width;
  r.encoding = "rgb8";
  r.is_bigendian = 0;
  r.step = m.width * 3;
  r.data = m.data;
  return r;
}

}  // namespace sail::protocol
