# Headless simulation server: Bullet worlds, rendering, DDS bridge, clocks.
sail_add_library(sail_server
  SOURCES src/physics_world.cc src/urdf_multibody.cc src/gripper_servo.cc src/sim_robot.cc src/shapes.cc
          src/task.cc src/deformable_body.cc src/cloth.cc src/soft_body.cc src/deformable_forces.cc src/marks.cc src/sim_world.cc src/served_world.cc src/world_runner.cc src/egl_context.cc src/render_mesh.cc src/mesh_lod.cc src/deformable_meshes.cc src/renderer.cc src/image_io.cc
  PUBLIC_DEPS sail_robots sail_worlds sail_protocol PkgConfig::BULLET
  PRIVATE_DEPS assimp::assimp meshoptimizer::meshoptimizer OpenGL::EGL OpenGL::OpenGL opencv_core opencv_imgproc opencv_imgcodecs opencv_videoio)
