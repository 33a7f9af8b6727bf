# Baking (the paper's real-robot task, in a commercial kitchen): put the
# bowl precisely on the oven's rack, then close the oven's door, a
# contact-rich push round the door's arc. A countertop combi oven
# (worlds/assets/combi_oven.urdf) stands in front of the arm with its
# opening towards it and its door swung open to the right; the bowl stands
# on the table to the left. Franka Panda at the origin on a table whose top
# is z = 0. Units: SI.
name: baking
physics:
  dt_s: 0.001
  solver_iterations: 50
  control_period_ticks: 2
t_max_s: 50.0
floor_z_m: -0.75

scenery:
  - name: table
    shape: {box: [1.2, 1.2, 0.05]}
    pose: {xyz: [0.4, 0.0, -0.025]}
    color: [0.55, 0.56, 0.58, 1.0]
    friction: 0.9

robots:
  - name: panda
    robot: franka_panda
    base_pose: {xyz: [0.0, 0.0, 0.0]}
    initial_gripper_width_m: 0.08

articulations:
  # The oven's front face is at x 0.55 m; its door's hinge at (0.54, -0.13).
  # Open 1.45 to 1.70 rad, the door lies along the arm's right, its free
  # edge 0.2 m in front of the base.
  - name: oven
    urdf: assets/combi_oven.urdf
    base_pose: {xyz: [0.72, 0.04, 0.0]}
    joints:
      door_hinge: {initial: 1.45, randomize: [0.0, 0.25]}
    friction: 0.7

objects:
  - name: bowl
    shape: {cup: {radius_m: 0.035, height_m: 0.05, wall_m: 0.006}}
    mass_kg: 0.25
    friction: 1.0
    color: [0.93, 0.90, 0.82, 1.0]
    pose: {xyz: [0.42, 0.26, 0.0]}
    randomize: {x_m: [-0.04, 0.04], y_m: [-0.04, 0.04], color_jitter: 0.05}

cameras:
  - name: front
    look_at: {eye: [-0.05, 0.62, 0.85], target: [0.55, 0.06, 0.10]}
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

# The door closed (within 0.05 rad, under 3 degrees; against its stop it
# reads 0) with the bowl resting upright on the rack, wholly on it and
# inside the chamber: its bottom within 1.5 cm of the rack's top (z 0.10 in
# the oven's frame), its centre 3.5 cm (its radius) inside the rack's edges.
# Closing the door on an empty oven, leaving the bowl on the chamber's floor
# or the door open is not success.
success:
  hold_s: 0.5
  all:
    - kind: in_region
      objects: [bowl]
      frame: oven/oven
      region: {min: [-0.125, -0.10, 0.095], max: [0.105, 0.10, 0.115]}
    - {kind: joint, joint: oven/door_hinge, min: -0.01, max: 0.05}
