add_executable(sail main.cc cmd_model.cc cmd_server.cc cmd_client.cc cmd_render.cc cmd_demos.cc cmd_label.cc cmd_train.cc cmd_rollout.cc cmd_eval.cc cmd_sweep.cc cmd_monitor.cc)
target_include_directories(sail PRIVATE ${PROJECT_SOURCE_DIR})
target_link_libraries(sail PRIVATE sail_warnings sail_robots sail_server sail_client sail_rollout sail_policy sail_plot sail_eval CLI11::CLI11 nlohmann_json::nlohmann_json)
