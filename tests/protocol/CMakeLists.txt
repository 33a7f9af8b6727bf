sail_add_test(protocol_test SOURCES dds_test.cc DEPS sail_protocol LABELS unit)
sail_add_test(protocol_loopback_sockets_test SOURCES loopback_sockets_test.cc DEPS sail_protocol
  LABELS unit)
# Needs no RouDi running: never beside the shared-memory test, which starts one.
add_executable(protocol_shm_fallback_test shm_fallback_test.cc)
target_link_libraries(protocol_shm_fallback_test PRIVATE sail_warnings sail_protocol GTest::gtest
  GTest::gtest_main)
target_compile_definitions(protocol_shm_fallback_test PRIVATE SAIL_TEST_DATA_DIR="${PROJECT_SOURCE_DIR}")
gtest_discover_tests(protocol_shm_fallback_test
  PROPERTIES LABELS unit RESOURCE_LOCK iceoryx DISCOVERY_TIMEOUT 60)

# DDS Security: two fleets of keys from scripts/make-eval-keys.sh (openssl),
# a publishing peer in a process of its own.
add_executable(sail_dds_security_peer dds_security_peer.cc)
target_link_libraries(sail_dds_security_peer PRIVATE sail_protocol)
sail_add_test(protocol_security_test SOURCES dds_security_test.cc DEPS sail_protocol LABELS unit)
target_compile_definitions(protocol_security_test PRIVATE
  SAIL_DDS_SECURITY_PEER="$<TARGET_FILE:sail_dds_security_peer>")
add_dependencies(protocol_security_test sail_dds_security_peer)
add_subdirectory(ros)
