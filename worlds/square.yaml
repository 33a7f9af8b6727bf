# Square: slide the square nut (by its handle) over the square peg.
# Franka Panda at the origin on a table whose top is z = 0. Units: SI.
name: square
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
  - name: peg
    shape: {box: [0.025, 0.025, 0.1]}
    pose: {xyz: [0.55, 0.15, 0.05]}
    color: [0.75, 0.6, 0.25, 1.0]
    friction: 0.5

robots:
  - name: panda
    robot: franka_panda
    base_pose: {xyz: [0.0, 0.0, 0.0]}
    initial_gripper_width_m: 0.08

objects:
  - name: nut
    # A square ring (outer 0.08, hole 0.04, 0.02 high) with a handle along +x;
    # origin at the ring's centre, on its underside.
    shape:
      boxes:
        - {size: [0.08, 0.02, 0.02], xyz: [0.0, 0.03, 0.01]}
        - {size: [0.08, 0.02, 0.02], xyz: [0.0, -0.03, 0.01]}
        - {size: [0.02, 0.04, 0.02], xyz: [0.03, 0.0, 0.01]}
        - {size: [0.02, 0.04, 0.02], xyz: [-0.03, 0.0, 0.01]}
        - {size: [0.06, 0.02, 0.02], xyz: [0.07, 0.0, 0.01]}
    mass_kg: 0.06
    friction: 0.9
    color: [0.55, 0.55, 0.6, 1.0]
    pose: {xyz: [0.45, -0.15, 0.0]}
    randomize: {x_m: [-0.04, 0.04], y_m: [-0.05, 0.05], yaw_rad: [-0.6, 0.6], color_jitter: 0.05}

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
  kind: in_region
  objects: [nut]
  region: {min: [0.54, 0.14, -0.005], max: [0.56, 0.16, 0.03]}
  hold_s: 0.5
