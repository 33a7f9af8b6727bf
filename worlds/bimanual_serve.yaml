# Bimanual Serve: arm_a picks the peach, arm_b picks the bowl by its rim;
# they meet over the table, the peach goes into the bowl, and arm_b sets the
# bowl down on the serving mat. Two UR5e arms face each other across the
# table (top at z = 0); each DH base frame reaches along its -x, so arm_a
# (yaw pi) reaches towards +x and arm_b towards -x. Units: SI.
name: bimanual_serve
physics:
  dt_s: 0.001
  solver_iterations: 50
  control_period_ticks: 2
t_max_s: 40.0
floor_z_m: -0.75

scenery:
  - name: table
    shape: {box: [1.6, 1.0, 0.05]}
    pose: {xyz: [0.0, 0.0, -0.025]}
    color: [0.55, 0.55, 0.58, 1.0]
    friction: 0.9
    texture: wood
  - name: serving_mat
    shape: {box: [0.22, 0.22, 0.004]}
    pose: {xyz: [0.1, 0.3, 0.002]}
    color: [0.2, 0.5, 0.3, 1.0]

robots:
  - name: arm_a
    robot: ur5e
    base_pose: {xyz: [-0.7, 0.0, 0.0], rpy: [0.0, 0.0, 3.14159265358979]}
  - name: arm_b
    robot: ur5e
    base_pose: {xyz: [0.7, 0.0, 0.0]}

objects:
  - name: peach
    shape: {sphere: {radius_m: 0.03}}
    mass_kg: 0.1
    friction: 1.0
    rolling_friction: 0.01
    color: [0.98, 0.62, 0.35, 1.0]
    pose: {xyz: [-0.3, -0.15, 0.03]}
    randomize: {x_m: [-0.04, 0.04], y_m: [-0.05, 0.05], color_jitter: 0.05}
  - name: bowl
    shape: {cup: {radius_m: 0.07, height_m: 0.05, wall_m: 0.005}}
    mass_kg: 0.12
    friction: 1.0
    color: [0.92, 0.92, 0.9, 1.0]
    pose: {xyz: [0.3, -0.15, 0.0]}
    randomize: {x_m: [-0.04, 0.04], y_m: [-0.05, 0.05], mass_scale: [0.9, 1.1]}

cameras:
  - name: scene
    look_at: {eye: [0.0, -1.5, 1.2], target: [0.0, 0.0, 0.2]}
    width_px: 320
    height_px: 240
    rate_hz: 30
  - name: wrist_a
    attach_to: {robot: arm_a, link: gripper_base}
    pose: {xyz: [0.08, 0.0, 0.06], rpy: [-0.45, 0.0, 1.5707963]}
    width_px: 128
    height_px: 128
    vertical_fov_rad: 1.0
    rate_hz: 60
  - name: wrist_b
    attach_to: {robot: arm_b, link: gripper_base}
    pose: {xyz: [0.08, 0.0, 0.06], rpy: [-0.45, 0.0, 1.5707963]}
    width_px: 128
    height_px: 128
    vertical_fov_rad: 1.0
    rate_hz: 60

success:
  hold_s: 0.5
  all:
    - kind: stacked
      objects: [peach, bowl]
      tolerance_m: 0.05
      height_m: 0.06
    - kind: in_region
      objects: [bowl]
      region: {min: [-0.01, 0.19, -0.01], max: [0.21, 0.41, 0.03]}
    # Both let go: the peach dropped in, the bowl set down and left.
    - kind: released
      objects: [peach, bowl]
