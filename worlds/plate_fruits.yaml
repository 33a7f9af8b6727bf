# Plate Fruits: the apple, then the orange, from the tray onto the plate.
# Franka Panda at the origin on a table whose top is z = 0. Units: SI.
name: plate_fruits
physics:
  dt_s: 0.001
  solver_iterations: 50
  control_period_ticks: 2
t_max_s: 30.0
floor_z_m: -0.75

scenery:
  - name: table
    shape: {box: [1.2, 1.2, 0.05]}
    pose: {xyz: [0.4, 0.0, -0.025]}
    color: [0.62, 0.46, 0.32, 1.0]
    friction: 0.9
    texture: wood
  - name: tray
    shape:
      boxes:
        - {size: [0.16, 0.3, 0.01], xyz: [0.0, 0.0, 0.005]}
        - {size: [0.16, 0.01, 0.03], xyz: [0.0, 0.145, 0.015]}
        - {size: [0.16, 0.01, 0.03], xyz: [0.0, -0.145, 0.015]}
        - {size: [0.01, 0.28, 0.03], xyz: [0.075, 0.0, 0.015]}
        - {size: [0.01, 0.28, 0.03], xyz: [-0.075, 0.0, 0.015]}
    pose: {xyz: [0.45, -0.18, 0.0]}
    color: [0.45, 0.3, 0.2, 1.0]
    friction: 0.9
  - name: plate
    shape: {cup: {radius_m: 0.1, height_m: 0.02, wall_m: 0.006}}
    pose: {xyz: [0.5, 0.2, 0.0]}
    color: [0.95, 0.95, 0.93, 1.0]
    friction: 0.9

robots:
  - name: panda
    robot: franka_panda
    base_pose: {xyz: [0.0, 0.0, 0.0]}
    initial_gripper_width_m: 0.08

objects:
  - name: apple
    shape: {sphere: {radius_m: 0.03}}
    mass_kg: 0.1
    friction: 1.0
    rolling_friction: 0.01
    color: [0.8, 0.12, 0.1, 1.0]
    pose: {xyz: [0.45, -0.24, 0.04]}
    randomize: {x_m: [-0.02, 0.02], y_m: [-0.02, 0.02], color_jitter: 0.05, swap_group: fruits}
  - name: orange
    shape: {sphere: {radius_m: 0.03}}
    mass_kg: 0.1
    friction: 1.0
    rolling_friction: 0.01
    color: [0.98, 0.55, 0.1, 1.0]
    pose: {xyz: [0.45, -0.12, 0.04]}
    randomize: {x_m: [-0.02, 0.02], y_m: [-0.02, 0.02], color_jitter: 0.05, swap_group: fruits}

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

success:
  hold_s: 0.5
  all:
    - kind: entered_in_order
      objects: [apple, orange]
      region: {min: [0.41, 0.11, 0.0], max: [0.59, 0.29, 0.08]}
