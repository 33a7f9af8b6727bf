sail_add_test(rollout_test SOURCES rollout_test.cc DEPS sail_rollout LABELS unit)
