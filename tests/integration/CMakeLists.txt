# Server and clients as separate processes over DDS (loopback, a domain per
# test process).
add_executable(sail_gravity_client gravity_client.cc)
target_link_libraries(sail_gravity_client PRIVATE sail_warnings sail_client sail_robots)

foreach(name server_client control camera_stream latency)
  sail_add_test(integration_${name}_test
    SOURCES ${name}_test.cc
    DEPS sail_client sail_robots
    LABELS integration)
  target_compile_definitions(integration_${name}_test PRIVATE
    SAIL_EXECUTABLE="$<TARGET_FILE:sail>" SAIL_GRAVITY_CLIENT="$<TARGET_FILE:sail_gravity_client>")
  add_dependencies(integration_${name}_test sail sail_gravity_client)
endforeach()

sail_add_test(integration_collect_test SOURCES collect_test.cc DEPS sail_dataset LABELS integration)
target_compile_definitions(integration_collect_test PRIVATE SAIL_EXECUTABLE="$<TARGET_FILE:sail>")
add_dependencies(integration_collect_test sail)

sail_add_test(integration_policy_dds_test SOURCES policy_dds_test.cc DEPS sail_rollout sail_client
  LABELS integration)
target_compile_definitions(integration_policy_dds_test PRIVATE SAIL_EXECUTABLE="$<TARGET_FILE:sail>")
add_dependencies(integration_policy_dds_test sail)

sail_add_test(integration_eval_test SOURCES eval_test.cc DEPS sail_eval LABELS integration)
target_compile_definitions(integration_eval_test PRIVATE SAIL_EXECUTABLE="$<TARGET_FILE:sail>")
add_dependencies(integration_eval_test sail)

# A remote worker on a second "host": two network namespaces and a veth pair
# (root only; skipped elsewhere).
add_test(NAME integration_remote_worker_netns
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/remote_worker_netns.sh $<TARGET_FILE:sail> ${PROJECT_SOURCE_DIR})
set_tests_properties(integration_remote_worker_netns PROPERTIES
  LABELS "integration;netns" SKIP_RETURN_CODE 77 TIMEOUT 900)
# The loopback configuration is loopback-only in fact: datagrams from a
# second interface reach no socket of the server (root only; skipped elsewhere).
add_test(NAME integration_loopback_only_netns
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/loopback_only_netns.sh $<TARGET_FILE:sail> ${PROJECT_SOURCE_DIR})
set_tests_properties(integration_loopback_only_netns PROPERTIES
  LABELS "integration;netns" SKIP_RETURN_CODE 77 TIMEOUT 120)

# `sail eval --slurm` against a one-node Slurm cluster started from Debian's
# packages (skipped only where its daemons cannot start).
add_test(NAME integration_slurm_eval
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/slurm_eval_test.sh $<TARGET_FILE:sail> ${PROJECT_SOURCE_DIR})
set_tests_properties(integration_slurm_eval PROPERTIES
  LABELS "integration;slurm" SKIP_RETURN_CODE 77 TIMEOUT 600 RESOURCE_LOCK slurm)
# scripts/slurm/train.sbatch: two trainings as a job array, one requeued
# mid-run and resumed from the state sail train saved on the SIGTERM.
add_test(NAME integration_slurm_train
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/slurm_train_test.sh $<TARGET_FILE:sail> ${PROJECT_SOURCE_DIR})
set_tests_properties(integration_slurm_train PROPERTIES
  LABELS "integration;slurm" SKIP_RETURN_CODE 77 TIMEOUT 600 RESOURCE_LOCK slurm)

# DDS Security on the robot command path: the server and a would-be
# commander with various keys as processes of their own.
add_executable(sail_robot_command_peer robot_command_peer.cc)
target_link_libraries(sail_robot_command_peer PRIVATE sail_warnings sail_protocol)
sail_add_test(integration_robot_security_test SOURCES robot_security_test.cc DEPS sail_client
  LABELS integration)
target_compile_definitions(integration_robot_security_test PRIVATE SAIL_EXECUTABLE="$<TARGET_FILE:sail>"
  SAIL_ROBOT_COMMAND_PEER="$<TARGET_FILE:sail_robot_command_peer>")
add_dependencies(integration_robot_security_test sail sail_robot_command_peer)

# DDS over iceoryx shared memory: a RouDi the test starts, peers and a
# lockstep evaluation as processes of their own. One RouDi serves the host,
# so these tests never run beside each other.
add_executable(sail_shm_peer shm_peer.cc)
target_link_libraries(sail_shm_peer PRIVATE sail_warnings sail_protocol)
target_compile_definitions(sail_shm_peer PRIVATE SAIL_TEST_DATA_DIR="${PROJECT_SOURCE_DIR}")
add_executable(integration_shared_memory_test shared_memory_test.cc)
target_link_libraries(integration_shared_memory_test PRIVATE sail_warnings sail_protocol
  GTest::gtest GTest::gtest_main)
target_compile_definitions(integration_shared_memory_test PRIVATE
  SAIL_TEST_DATA_DIR="${PROJECT_SOURCE_DIR}" SAIL_EXECUTABLE="$<TARGET_FILE:sail>"
  SAIL_SHM_PEER="$<TARGET_FILE:sail_shm_peer>")
add_dependencies(integration_shared_memory_test sail sail_shm_peer)
gtest_discover_tests(integration_shared_memory_test
  PROPERTIES LABELS integration RESOURCE_LOCK iceoryx DISCOVERY_TIMEOUT 60)
