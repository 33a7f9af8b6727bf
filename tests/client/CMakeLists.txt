sail_add_test(client_test SOURCES observation_cache_test.cc DEPS sail_client LABELS unit)
sail_add_test(client_runtime_test SOURCES runtime_test.cc DEPS sail_runtime LABELS unit)
sail_add_test(client_dds_robot_test SOURCES dds_robot_test.cc DEPS sail_client LABELS unit)
sail_add_test(client_fake_robot_test SOURCES fake_robot_test.cc DEPS sail_runtime LABELS unit)
sail_add_test(client_temporal_ensemble_test SOURCES temporal_ensemble_test.cc DEPS sail_runtime
  LABELS unit)
