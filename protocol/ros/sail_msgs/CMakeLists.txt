# The ROS 2 build of sail_msgs. In a ROS 2 workspace (copy or link this
# folder into src/ and run colcon build) it uses rosidl_default_generators:
# every language and type support, rmw_cyclonedds_cpp's included. Where only
# Debian 12's ROS 2 interface tools are installed (rosidl-core, ament-cmake:
# no rmw, no rclcpp) it builds the C and C++ message code with their
# generators; sail-sim's tests build it that way (tests/protocol/ros).
cmake_minimum_required(VERSION 3.16)
project(sail_msgs)

find_package(ament_cmake REQUIRED)
find_package(rosidl_default_generators QUIET)
if(NOT rosidl_default_generators_FOUND)
  find_package(rosidl_cmake REQUIRED)
  find_package(rosidl_generator_c REQUIRED)
  find_package(rosidl_generator_cpp REQUIRED)
endif()

rosidl_generate_interfaces(${PROJECT_NAME}
  msg/Clock.msg
  msg/RobotState.msg
  msg/JointCommand.msg
  msg/ObjectState.msg
  msg/ArticulatedJoint.msg
  msg/ClothPoint.msg
  msg/Mark.msg
  msg/ObjectStates.msg
  msg/EpisodeControl.msg
  msg/Image.msg
  msg/ImageChunk.msg
  msg/CameraInfo.msg
  msg/RobotHealth.msg
  msg/StreamHealth.msg
  msg/EpisodeStatus.msg
  msg/ClientHealth.msg
  msg/JointDescription.msg
  msg/RobotDescription.msg
  msg/WorldDescription.msg)

if(rosidl_default_generators_FOUND)
  ament_export_dependencies(rosidl_default_runtime)
endif()
ament_package()
