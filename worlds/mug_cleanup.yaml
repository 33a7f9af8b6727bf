# Mug Cleanup (the MimicGen task): open the drawer, put the mug in it, close
# the drawer. A table-top cabinet (worlds/assets/cabinet_drawer.urdf) stands
# in front of the arm with its drawer towards it; the mug stands beside it.
# Franka Panda at the origin on a table whose top is z = 0. Units: SI.
name: mug_cleanup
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
    color: [0.62, 0.46, 0.32, 1.0]
    friction: 0.9
    texture: wood

robots:
  - name: panda
    robot: franka_panda
    base_pose: {xyz: [0.0, 0.0, 0.0]}
    initial_gripper_width_m: 0.08

articulations:
  # The drawer opens towards the arm (-x of the world): closed, its handle
  # is at x 0.51 m; fully open (0.22 m), at 0.29 m.
  - name: cabinet
    urdf: assets/cabinet_drawer.urdf
    base_pose: {xyz: [0.72, 0.12, 0.0]}
    joints:
      drawer_slide: {initial: 0.0, randomize: [0.0, 0.02]}
    friction: 0.8

objects:
  - name: mug
    shape: {cup: {radius_m: 0.032, height_m: 0.075, wall_m: 0.005}}
    mass_kg: 0.15
    friction: 1.0
    color: [0.15, 0.35, 0.75, 1.0]
    pose: {xyz: [0.48, -0.22, 0.0]}
    randomize: {x_m: [-0.05, 0.05], y_m: [-0.05, 0.05], color_jitter: 0.05}

cameras:
  - name: front
    look_at: {eye: [0.15, -0.95, 0.85], target: [0.5, 0.0, 0.05]}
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

# The drawer closed (within 1 cm; pressed against its stop the slide reads
# a hair below 0) with the mug standing inside it: its
# bottom on the drawer's floor, within the drawer's walls. Closing an empty
# drawer, or leaving the mug in an open one, is not success.
success:
  hold_s: 0.5
  all:
    - kind: in_region
      objects: [mug]
      frame: cabinet/drawer
      region: {min: [-0.15, -0.12, 0.0], max: [0.11, 0.12, 0.03]}
    - {kind: joint, joint: cabinet/drawer_slide, min: -0.005, max: 0.01}
