sail_add_test(policy_schedule_test SOURCES schedule_test.cc DEPS sail_policy LABELS unit)
sail_add_test(policy_test SOURCES policy_test.cc DEPS sail_policy LABELS unit)
sail_add_test(policy_act_policy_test SOURCES act_policy_test.cc DEPS sail_policy LABELS unit)
sail_add_test(policy_torchscript_test SOURCES torchscript_test.cc DEPS sail_policy ${TORCH_LIBRARIES} LABELS unit)
sail_add_test(policy_waypoints_test SOURCES waypoints_test.cc DEPS sail_policy LABELS unit)
sail_add_test(policy_bid_test SOURCES bid_test.cc DEPS sail_policy LABELS unit)
sail_add_test(policy_action_frame_test SOURCES action_frame_test.cc DEPS sail_policy LABELS unit)
# ACT's modules are private to policy/src: this test includes them from there.
sail_add_test(policy_act_model_test SOURCES act_model_test.cc DEPS sail_policy ${TORCH_LIBRARIES}
  LABELS unit)
target_include_directories(policy_act_model_test PRIVATE ${PROJECT_SOURCE_DIR}/policy/src)
