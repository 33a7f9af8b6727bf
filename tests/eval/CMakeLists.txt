sail_add_test(eval_metrics_test SOURCES metrics_test.cc DEPS sail_metrics LABELS unit)
sail_add_test(eval_runner_test SOURCES runner_test.cc DEPS sail_eval LABELS unit)
sail_add_test(eval_protocol_test SOURCES protocol_test.cc DEPS sail_eval LABELS unit)
sail_add_test(eval_report_test SOURCES report_test.cc DEPS sail_eval LABELS unit)
