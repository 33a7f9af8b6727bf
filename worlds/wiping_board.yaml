# Wiping Board (the paper's real-world contact-rich task): pick up the
# eraser and wipe the line drawn on the whiteboard, pressing on it. The
# board lies on the table in front of the arm; the eraser beside it. A cell
# of the line is wiped where the eraser presses on it with at least 2 N (the
# eraser's own weight is 0.6 N: resting on the line wipes nothing).
# Franka Panda at the origin on a table whose top is z = 0. Units: SI.
name: wiping_board
physics:
  dt_s: 0.001
  solver_iterations: 50
  control_period_ticks: 2
t_max_s: 40.0
floor_z_m: -0.75

scenery:
  - name: table
    shape: {box: [1.2, 1.2, 0.05]}
    pose: {xyz: [0.4, 0.0, -0.025]}
    color: [0.62, 0.46, 0.32, 1.0]
    friction: 0.9
    texture: wood
  - name: board
    shape: {box: [0.36, 0.26, 0.012]}
    pose: {xyz: [0.56, 0.06, 0.006]}
    color: [0.94, 0.95, 0.96, 1.0]
    friction: 0.4

robots:
  - name: panda
    robot: franka_panda
    base_pose: {xyz: [0.0, 0.0, 0.0]}
    initial_gripper_width_m: 0.08

objects:
  # A felt eraser: 7 cm long, 3.5 cm across the fingers, 3 cm tall.
  - name: eraser
    shape: {box: [0.07, 0.035, 0.03]}
    mass_kg: 0.06
    friction: 1.2
    color: [0.2, 0.2, 0.22, 1.0]
    pose: {xyz: [0.42, -0.22, 0.015]}
    randomize: {x_m: [-0.04, 0.04], y_m: [-0.03, 0.03], yaw_rad: [-0.4, 0.4], color_jitter: 0.05}

# An 18 cm line, 1.2 cm wide, anywhere on the board within 3 cm and turned
# by up to 0.6 rad.
marks:
  - name: line
    board: board
    eraser: eraser
    start_m: [0.47, 0.06]
    end_m: [0.65, 0.06]
    width_m: 0.012
    cell_m: 0.004
    min_force_n: 2.0
    color: [0.1, 0.15, 0.6, 1.0]
    randomize: {x_m: [-0.03, 0.03], y_m: [-0.03, 0.03], yaw_rad: [-0.6, 0.6]}

cameras:
  - name: front
    look_at: {eye: [1.25, 0.0, 0.75], target: [0.5, 0.0, 0.0]}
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

# At most 5 % of the line's cells still marked.
success:
  kind: wiped
  mark: line
  max_remaining: 0.05
