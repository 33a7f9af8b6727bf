# Stack: put the red cube on the green cube.
# Franka Panda at the origin on a table whose top is z = 0. Units: SI.
name: stack
physics:
  dt_s: 0.001
  solver_iterations: 50
  control_period_ticks: 2
t_max_s: 25.0
floor_z_m: -0.75

scenery:
  - name: table
    shape: {box: [1.2, 1.2, 0.05]}
    pose: {xyz: [0.4, 0.0, -0.025]}
    color: [0.62, 0.46, 0.32, 1.0]
    friction: 0.9
    texture: wood

robots:
  - name: panda
    robot: franka_panda
    base_pose: {xyz: [0.0, 0.0, 0.0]}
    initial_gripper_width_m: 0.08

objects:
  - name: cube_a
    shape: {box: [0.045, 0.045, 0.045]}
    mass_kg: 0.08
    friction: 1.0
    color: [0.85, 0.15, 0.12, 1.0]
    pose: {xyz: [0.5, -0.12, 0.0225]}
    randomize: {x_m: [-0.06, 0.06], y_m: [-0.06, 0.06], yaw_rad: [-0.785, 0.785], color_jitter: 0.05}
  - name: cube_b
    shape: {box: [0.06, 0.06, 0.06]}
    mass_kg: 0.15
    friction: 1.0
    color: [0.15, 0.65, 0.2, 1.0]
    pose: {xyz: [0.5, 0.12, 0.03]}
    randomize: {x_m: [-0.06, 0.06], y_m: [-0.06, 0.06], yaw_rad: [-0.785, 0.785], color_jitter: 0.05}

cameras:
  - name: front
    look_at: {eye: [1.45, 0.0, 0.85], target: [0.45, 0.0, 0.08]}
    width_px: 320
    height_px: 240
    vertical_fov_rad: 0.8
    rate_hz: 30
  - name: wrist
    attach_to: {robot: panda, link: panda_hand}
    pose: {xyz: [-0.09, 0.0, 0.05], rpy: [-0.45, 0.0, -1.5707963]}
    width_px: 128
    height_px: 128
    vertical_fov_rad: 1.0
    rate_hz: 60

# Stacked and let go: a cube still in the fingers does not count.
success:
  hold_s: 0.5
  all:
    - kind: stacked
      objects: [cube_a, cube_b]
      tolerance_m: 0.03
      height_m: 0.07
    - kind: released
      objects: [cube_a]
