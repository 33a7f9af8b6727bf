# Builds ros2_check.cc against the message code that ROS 2's generators
# wrote for protocol/ros/sail_msgs (-DSAIL_MSGS_BUILD=<its build folder>).
cmake_minimum_required(VERSION 3.16)
project(sail_msgs_ros2_check CXX C)
find_package(rosidl_runtime_c REQUIRED)
find_package(rosidl_runtime_cpp REQUIRED)
find_library(sail_msgs_c sail_msgs__rosidl_generator_c PATHS ${SAIL_MSGS_BUILD} NO_DEFAULT_PATH
  REQUIRED)
add_executable(ros2_check ros2_check.cc)
set_target_properties(ros2_check PROPERTIES CXX_STANDARD 17)
target_include_directories(ros2_check PRIVATE ${SAIL_MSGS_BUILD}/rosidl_generator_cpp
  ${SAIL_MSGS_BUILD}/rosidl_generator_c)
target_link_libraries(ros2_check PRIVATE ${sail_msgs_c} rosidl_runtime_c::rosidl_runtime_c
  rosidl_runtime_cpp::rosidl_runtime_cpp)
target_compile_options(ros2_check PRIVATE -Wall -Wextra -Werror)
