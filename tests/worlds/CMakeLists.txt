sail_add_test(worlds_test SOURCES world_spec_test.cc demonstrator_test.cc DEPS sail_worlds LABELS unit)
