# Pack Chicken (the paper's real-robot packing task): two soft rubber
# chicken breasts, no two alike, go side by side into a container that
# barely holds them; the second lies across the first's direction, so the
# arm turns it a quarter turn on the way. A UR5e on the table (top at
# z = 0) with its base at the origin, turned so that it reaches towards +x.
# Units: SI.
name: pack_chicken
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
    color: [0.62, 0.64, 0.66, 1.0]
    friction: 0.9
  # A food container: 16 x 17 cm inside, 4.5 cm deep; its floor's top at
  # z 0.006. Two breasts, each up to 5.8 cm wide, and the fingers on
  # their outer sides (1.8 cm each) fill its width.
  - name: container
    shape:
      boxes:
        - {size: [0.176, 0.186, 0.006], xyz: [0.0, 0.0, 0.003]}
        - {size: [0.176, 0.008, 0.045], xyz: [0.0, 0.089, 0.0285]}
        - {size: [0.176, 0.008, 0.045], xyz: [0.0, -0.089, 0.0285]}
        - {size: [0.008, 0.17, 0.045], xyz: [0.084, 0.0, 0.0285]}
        - {size: [0.008, 0.17, 0.045], xyz: [-0.084, 0.0, 0.0285]}
    pose: {xyz: [0.50, -0.22, 0.0]}
    color: [0.85, 0.88, 0.92, 1.0]
    friction: 0.6

robots:
  - name: arm
    robot: ur5e
    base_pose: {xyz: [0.0, 0.0, 0.0], rpy: [0.0, 0.0, 3.14159265358979]}

# Each breast: a 12 x 6.5 x 2.5 cm lump (rounded, its +x end 30 % narrower
# and thinner), its length and width scaled by 0.9-1.08 and 0.88-1.05 each
# episode; 120 g of rubber. breast_a lies along the container's length,
# breast_b across it.
objects:
  - name: breast_a
    shape: {box: [0.12, 0.065, 0.025]}
    soft: {nodes: [8, 4, 2], elastic_stiffness: 500.0, damping_stiffness: 0.05, rounding: 0.35,
           taper: 0.3, length_scale: [0.9, 1.08], width_scale: [0.88, 1.05]}
    mass_kg: 0.12
    friction: 0.9
    color: [0.93, 0.74, 0.68, 1.0]
    pose: {xyz: [0.34, 0.08, 0.0125]}
    randomize: {x_m: [-0.03, 0.03], y_m: [-0.03, 0.03], yaw_rad: [-0.3, 0.3], color_jitter: 0.03}
  - name: breast_b
    shape: {box: [0.12, 0.065, 0.025]}
    soft: {nodes: [8, 4, 2], elastic_stiffness: 500.0, damping_stiffness: 0.05, rounding: 0.35,
           taper: 0.3, length_scale: [0.9, 1.08], width_scale: [0.88, 1.05]}
    mass_kg: 0.12
    friction: 0.9
    color: [0.93, 0.74, 0.68, 1.0]
    pose: {xyz: [0.52, 0.24, 0.0125], rpy: [0.0, 0.0, 1.5707963]}
    randomize: {x_m: [-0.03, 0.03], y_m: [-0.03, 0.03], yaw_rad: [-0.3, 0.3], color_jitter: 0.03}

cameras:
  - name: front
    look_at: {eye: [0.78, 0.12, 0.42], target: [0.42, -0.04, 0.0]}
    width_px: 320
    height_px: 240
    vertical_fov_rad: 0.8
    rate_hz: 30
  - name: wrist
    attach_to: {robot: arm, link: gripper_base}
    pose: {xyz: [0.08, 0.0, 0.06], rpy: [-0.45, 0.0, 1.5707963]}
    width_px: 128
    height_px: 128
    vertical_fov_rad: 1.0
    rate_hz: 60

# Both breasts lying flat inside the container (their fitted centres
# within it, no higher than a breast resting on its floor: one on the
# other, or draped over a wall, is higher) and let go.
success:
  hold_s: 0.5
  all:
    - kind: in_region
      objects: [breast_a, breast_b]
      region: {min: [0.47, -0.28, 0.008], max: [0.53, -0.16, 0.028]}
    - {kind: released, objects: [breast_b]}
