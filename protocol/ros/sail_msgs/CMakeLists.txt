# The ROS 2 build of sail_msgs (in a colcon workspace: copy or link this
# folder into src/ and run colcon build). sail-sim's own build does not use
# this file: ROS 2 is not packaged in Debian 12, so tests/protocol/ros
# converts the .msg files the way rosidl does and checks the result against
# protocol/idl/sail_msgs.idl with Cyclone's idlc.
cmake_minimum_required(VERSION 3.16)
project(sail_msgs)

find_package(ament_cmake REQUIRED)
find_package(rosidl_default_generators REQUIRED)

rosidl_generate_interfaces(${PROJECT_NAME}
  msg/Clock.msg
  msg/RobotState.msg
  msg/JointCommand.msg
  msg/ObjectState.msg
  msg/ObjectStates.msg
  msg/EpisodeControl.msg
  msg/Image.msg
  msg/CameraInfo.msg
  msg/RobotHealth.msg
  msg/StreamHealth.msg
  msg/EpisodeStatus.msg
  msg/ClientHealth.msg
  msg/JointDescription.msg
  msg/RobotDescription.msg
  msg/WorldDescription.msg)

ament_export_dependencies(rosidl_default_runtime)
ament_package()
