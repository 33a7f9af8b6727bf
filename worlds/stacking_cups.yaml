# Stacking Cups: three upside-down cups into a pyramid (two side by side, one on top).
# Franka Panda at the origin on a table whose top is z = 0. Units: SI.
# The cups keep their places (only jittered): like the paper's speed stacking,
# the sequence is fixed (cup_b beside cup_a, cup_c on top), and the observation
# lists cups by name, so a shuffled layout would leave a policy to guess roles.
name: stacking_cups
physics:
  dt_s: 0.001
  solver_iterations: 50
  control_period_ticks: 2
t_max_s: 40.0  # demos with the release take 18-29.5 s (200 demos); 30 s left no slack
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
  - name: cup_a
    # An upside-down cup (open end on the table): origin on its closed end.
    shape: {cup: {radius_m: 0.03, height_m: 0.07, wall_m: 0.004}}
    mass_kg: 0.05
    friction: 1.0
    color: [0.95, 0.8, 0.2, 1.0]
    pose: {xyz: [0.5, 0.0, 0.07], rpy: [3.14159265358979, 0.0, 0.0]}
    randomize: {x_m: [-0.03, 0.03], y_m: [-0.03, 0.03], color_jitter: 0.05}
  - name: cup_b
    # An upside-down cup (open end on the table): origin on its closed end.
    shape: {cup: {radius_m: 0.03, height_m: 0.07, wall_m: 0.004}}
    mass_kg: 0.05
    friction: 1.0
    color: [0.9, 0.35, 0.6, 1.0]
    pose: {xyz: [0.42, -0.2, 0.07], rpy: [3.14159265358979, 0.0, 0.0]}
    randomize: {x_m: [-0.03, 0.03], y_m: [-0.03, 0.03], color_jitter: 0.05}
  - name: cup_c
    # An upside-down cup (open end on the table): origin on its closed end.
    shape: {cup: {radius_m: 0.03, height_m: 0.07, wall_m: 0.004}}
    mass_kg: 0.05
    friction: 1.0
    color: [0.3, 0.75, 0.85, 1.0]
    pose: {xyz: [0.42, 0.2, 0.07], rpy: [3.14159265358979, 0.0, 0.0]}
    randomize: {x_m: [-0.03, 0.03], y_m: [-0.03, 0.03], color_jitter: 0.05}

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
    - kind: pyramid
      objects: [cup_a, cup_b, cup_c]
      spacing_m: 0.085
      # The top cup resting on the bases rises 7 cm (a cup's height) above them.
      height_m: 0.05
      max_height_m: 0.085
      tolerance_m: 0.025
    # The top cup let go: a pyramid still held in the fingers is not done.
    - kind: released
      objects: [cup_c]
