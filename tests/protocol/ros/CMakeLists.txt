# The ROS 2 interface package protocol/ros/sail_msgs against the contract's
# IDL: the IDL that ROS 2 makes of the .msg files, through Cyclone's idlc,
# must give every type the XTypes type information of
# protocol/idl/sail_msgs.idl, and a client built from it alone must decode
# what sail-sim publishes. The same holds for the ROS 2 layouts the server
# publishes with --ros (rosgraph_msgs/Clock, sensor_msgs/Image and
# CameraInfo): ros2/ holds those packages' field layouts as .msg files. And the package builds as
# ROS 2 builds it (protocol_ros2_package_builds).
set(ros2 ${CMAKE_CURRENT_SOURCE_DIR}/ros2)
set(from_msg ${CMAKE_CURRENT_BINARY_DIR}/sail_msgs.idl)
set(rosidl_out ${CMAKE_CURRENT_BINARY_DIR}/rosidl)
set(to_dds ${CMAKE_CURRENT_SOURCE_DIR}/ros_idl_to_dds.py)
# ROS 2's own translator (rosidl_adapter, `rosidl translate`) writes the IDL
# of each package's .msg files; ros_idl_to_dds.py then names the types as
# rmw_cyclonedds_cpp does on the wire (in any order within a package).
# Packages in dependency order; every .msg file of each.
set(packages builtin_interfaces std_msgs rosgraph_msgs sensor_msgs sail_msgs)
set(translate_commands "")
set(msg_files "")
set(package_dirs "")
foreach(package IN LISTS packages)
  set(package_root ${ros2}/${package})
  if(package STREQUAL "sail_msgs")
    set(package_root ${PROJECT_SOURCE_DIR}/protocol/ros/sail_msgs)
  endif()
  file(GLOB names CONFIGURE_DEPENDS RELATIVE ${package_root}/msg ${package_root}/msg/*.msg)
  list(TRANSFORM names REPLACE "\\.msg$" "")
  set(files ${names})
  list(TRANSFORM files PREPEND ${package_root}:msg/)
  list(TRANSFORM files APPEND .msg)
  list(APPEND translate_commands COMMAND ${CMAKE_COMMAND} -E rm -rf ${rosidl_out}/${package}
    COMMAND ${SAIL_ROSIDL} translate --to idl -o ${rosidl_out}/${package} -I ${rosidl_out}
      ${package} ${files})
  set(paths ${names})
  list(TRANSFORM paths PREPEND ${package_root}/msg/)
  list(TRANSFORM paths APPEND .msg)
  list(APPEND msg_files ${paths})
  list(APPEND package_dirs ${rosidl_out}/${package})
endforeach()
add_custom_command(OUTPUT ${from_msg}
  ${translate_commands}
  COMMAND ${SAIL_PYTHON3} ${to_dds} ${from_msg} ${package_dirs}
  DEPENDS ${msg_files} ${to_dds}
  COMMENT "IDL of the ROS 2 .msg files (rosidl translate)")
idlc_generate(TARGET sail_msgs_from_msg FILES ${from_msg} WARNINGS no-implicit-extensibility)

# One peer per origin of the types: the .msg files, the contract's IDL.
foreach(origin msg idl)
  add_executable(sail_msg_peer_from_${origin} msg_peer.cc)
  target_link_libraries(sail_msg_peer_from_${origin} PRIVATE sail_warnings CycloneDDS::ddsc)
endforeach()
target_link_libraries(sail_msg_peer_from_msg PRIVATE sail_msgs_from_msg)
target_link_libraries(sail_msg_peer_from_idl PRIVATE sail_msgs_idl)

sail_add_test(protocol_ros_msgs_test SOURCES ros_msgs_test.cc DEPS sail_protocol LABELS unit)
target_compile_definitions(protocol_ros_msgs_test PRIVATE
  SAIL_MSG_PEER_FROM_MSG="$<TARGET_FILE:sail_msg_peer_from_msg>"
  SAIL_MSG_PEER_FROM_IDL="$<TARGET_FILE:sail_msg_peer_from_idl>")
add_dependencies(protocol_ros_msgs_test sail_msg_peer_from_msg sail_msg_peer_from_idl)

# The package built as ROS 2 builds it: ament, rosidl's C and C++ generators.
add_test(NAME protocol_ros2_package_builds
  COMMAND ${CMAKE_COMMAND} -DPACKAGE=${PROJECT_SOURCE_DIR}/protocol/ros/sail_msgs
    -DCHECK=${CMAKE_CURRENT_SOURCE_DIR}/ros2_check -DWORK=${CMAKE_CURRENT_BINARY_DIR}/ros2_build
    -DPYTHON3=${SAIL_PYTHON3} -DGENERATOR=${CMAKE_GENERATOR}
    -P ${CMAKE_CURRENT_SOURCE_DIR}/BuildRos2Package.cmake)
set_tests_properties(protocol_ros2_package_builds PROPERTIES LABELS unit TIMEOUT 300)
