sail_add_test(policy_schedule_test SOURCES schedule_test.cc DEPS sail_policy LABELS unit)
sail_add_test(policy_test SOURCES policy_test.cc DEPS sail_policy LABELS unit)
sail_add_test(policy_torchscript_test SOURCES torchscript_test.cc DEPS sail_policy ${TORCH_LIBRARIES} LABELS unit)
sail_add_test(policy_waypoints_test SOURCES waypoints_test.cc DEPS sail_policy LABELS unit)
