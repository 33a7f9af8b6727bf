sail_add_test(common_test SOURCES check_test.cc child_process_test.cc latency_test.cc strings_test.cc enum_names_test.cc files_test.cc DEPS sail_common LABELS unit)
