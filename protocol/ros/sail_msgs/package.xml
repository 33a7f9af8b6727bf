<?xml version="1.0"?>
<package format="3">
  <name>sail_msgs</name>
  <version>0.1.0</version>
  <description>
    The topic contract of sail-sim's simulation server (robot state, joint
    commands, episode control and status, camera frames, the world's
    description) as ROS 2 interfaces. The types are those of
    protocol/idl/sail_msgs.idl; sail-sim's tests check that the IDL ROS 2
    generates from these files gives every type the same XTypes type
    information, so a ROS 2 node on rmw_cyclonedds_cpp talks to the server
    without a bridge.
  </description>
  <maintainer email="sail-sim@example.com">sail-sim</maintainer>
  <license>Apache-2.0</license>

  <buildtool_depend>ament_cmake</buildtool_depend>
  <buildtool_depend>rosidl_default_generators</buildtool_depend>
  <exec_depend>rosidl_default_runtime</exec_depend>
  <member_of_group>rosidl_interface_packages</member_of_group>

  <export>
    <build_type>ament_cmake</build_type>
  </export>
</package>
