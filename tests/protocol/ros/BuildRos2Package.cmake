# Builds protocol/ros/sail_msgs as ROS 2 builds an interface package (ament
# and rosidl's C and C++ generators, Debian's rosidl-core and ament-cmake),
# then ros2_check against the code they wrote, and runs it.
#
# usage: cmake -DPACKAGE=<src> -DCHECK=<ros2_check src> -DWORK=<dir>
#              -DPYTHON3=<python3> -DGENERATOR=<cmake generator> -P BuildRos2Package.cmake
foreach(var PACKAGE CHECK WORK PYTHON3 GENERATOR)
  if(NOT DEFINED ${var})
    message(FATAL_ERROR "BuildRos2Package: -D${var}=... is required")
  endif()
endforeach()

function(run what)
  execute_process(COMMAND ${ARGN} RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE out)
  if(NOT rc EQUAL 0)
    message(FATAL_ERROR "${what} failed (${rc}):\n${out}")
  endif()
  message(STATUS "${what}: ok")
  set(last_output "${out}" PARENT_SCOPE)
endfunction()

file(REMOVE_RECURSE ${WORK})
run("configure sail_msgs with ament" ${CMAKE_COMMAND} -S ${PACKAGE} -B ${WORK}/sail_msgs
    -G ${GENERATOR} -DPython3_EXECUTABLE=${PYTHON3})
run("generate and build sail_msgs" ${CMAKE_COMMAND} --build ${WORK}/sail_msgs)
run("configure ros2_check" ${CMAKE_COMMAND} -S ${CHECK} -B ${WORK}/check -G ${GENERATOR}
    -DPython3_EXECUTABLE=${PYTHON3}
    -DSAIL_MSGS_BUILD=${WORK}/sail_msgs)
run("build ros2_check" ${CMAKE_COMMAND} --build ${WORK}/check)
run("run ros2_check" ${WORK}/check/ros2_check)
message("${last_output}")
