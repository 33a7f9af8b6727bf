# The ROS 2 interface package protocol/ros/sail_msgs against the contract's
# IDL: the IDL that ROS 2 makes of the .msg files, through Cyclone's idlc,
# must give every type the XTypes type information of
# protocol/idl/sail_msgs.idl, and a client built from it alone must decode
# what sail-sim publishes. The same holds for the ROS 2 layouts the server
# publishes with --ros (rosgraph_msgs/Clock, sensor_msgs/Image): ros2/ holds
# those packages' field layouts as .msg files.
set(msg_types Clock RobotState JointCommand ObjectState ObjectStates EpisodeControl Image
  CameraInfo RobotHealth StreamHealth EpisodeStatus ClientHealth JointDescription
  RobotDescription WorldDescription)
set(msg_dir ${PROJECT_SOURCE_DIR}/protocol/ros/sail_msgs/msg)
set(from_msg ${CMAKE_CURRENT_BINARY_DIR}/sail_msgs.idl)
set(msg_files ${msg_types})
list(TRANSFORM msg_files PREPEND ${msg_dir}/)
list(TRANSFORM msg_files APPEND .msg)
string(REPLACE ";" "," msg_type_list "${msg_types}")
set(to_idl ${PROJECT_SOURCE_DIR}/protocol/ros/msg_to_idl.cmake)
set(ros2 ${CMAKE_CURRENT_SOURCE_DIR}/ros2)
add_custom_command(OUTPUT ${from_msg}
  COMMAND ${CMAKE_COMMAND} -DMSG_DIR=${msg_dir} -DPACKAGE=sail_msgs -DTYPES=${msg_type_list}
    -DOUT=${from_msg} -P ${to_idl}
  COMMAND ${CMAKE_COMMAND} -DMSG_DIR=${ros2}/builtin_interfaces/msg -DPACKAGE=builtin_interfaces
    -DTYPES=Time -DOUT=${from_msg} -DAPPEND=ON -P ${to_idl}
  COMMAND ${CMAKE_COMMAND} -DMSG_DIR=${ros2}/std_msgs/msg -DPACKAGE=std_msgs -DTYPES=Header
    -DOUT=${from_msg} -DAPPEND=ON -P ${to_idl}
  COMMAND ${CMAKE_COMMAND} -DMSG_DIR=${ros2}/rosgraph_msgs/msg -DPACKAGE=rosgraph_msgs
    -DTYPES=Clock -DOUT=${from_msg} -DAPPEND=ON -P ${to_idl}
  COMMAND ${CMAKE_COMMAND} -DMSG_DIR=${ros2}/sensor_msgs/msg -DPACKAGE=sensor_msgs -DTYPES=Image
    -DOUT=${from_msg} -DAPPEND=ON -P ${to_idl}
  DEPENDS ${msg_files} ${to_idl} ${ros2}/builtin_interfaces/msg/Time.msg
    ${ros2}/std_msgs/msg/Header.msg ${ros2}/rosgraph_msgs/msg/Clock.msg
    ${ros2}/sensor_msgs/msg/Image.msg
  COMMENT "IDL of the ROS 2 .msg files")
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
