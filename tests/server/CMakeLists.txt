sail_add_test(server_physics_test
  SOURCES urdf_multibody_test.cc physics_world_test.cc
  DEPS sail_server
  LABELS unit)

sail_add_test(server_world_test
  SOURCES sim_world_test.cc gripper_servo_test.cc task_test.cc articulation_test.cc cloth_test.cc soft_object_test.cc marks_test.cc
  DEPS sail_server
  LABELS unit)

sail_add_test(server_renderer_test
  SOURCES renderer_test.cc
  DEPS sail_server opencv_core opencv_imgproc opencv_imgcodecs opencv_videoio
  LABELS unit)

sail_add_test(server_mesh_lod_test
  SOURCES mesh_lod_test.cc
  DEPS sail_server
  LABELS unit)

sail_add_test(server_served_world_test
  SOURCES served_world_test.cc
  DEPS sail_server
  LABELS unit)
