# Folding Cloth (the paper's real-world task, here in simulation): fold the
# cloth in half, its -y edge onto its +y edge. A 30 x 30 cm cloth of 12 x 12
# nodes (Bullet's deformable mass-spring model) lies flat on the table in
# front of the arm. Franka Panda at the origin on a table whose top is z = 0.
# Units: SI.
name: folding_cloth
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

robots:
  - name: panda
    robot: franka_panda
    base_pose: {xyz: [0.0, 0.0, 0.0]}
    initial_gripper_width_m: 0.08

cloths:
  - name: cloth
    size_m: [0.3, 0.3]
    nodes: [12, 12]
    pose: {xyz: [0.5, 0.0, 0.004]}
    mass_kg: 0.08
    elastic_stiffness: 200.0
    damping_stiffness: 0.05
    bending_stiffness: 2.0
    friction: 0.8
    color: [0.2, 0.45, 0.8, 1.0]
    randomize: {x_m: [-0.03, 0.03], y_m: [-0.03, 0.03], yaw_rad: [-0.2, 0.2]}

cameras:
  - name: front
    look_at: {eye: [1.3, 0.0, 0.9], target: [0.5, 0.0, 0.0]}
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

# Folded in half: each corner of the -y edge within 4 cm of the +y corner
# above or below it.
success:
  hold_s: 0.5
  all:
    - kind: folded
      pairs: [[cloth/c00, cloth/c01], [cloth/c10, cloth/c11]]
      max_distance_m: 0.04
