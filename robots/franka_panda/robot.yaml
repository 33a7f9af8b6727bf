# Franka Emika Panda with the Franka Hand. Units: SI (m, rad).
name: franka_panda
urdf: franka_panda.urdf
base_link: panda_link0
ee_link: panda_hand_tcp
gripper:
  joints: [panda_finger_joint1, panda_finger_joint2]
  # The Franka Hand opens to 80 mm: each finger travels 0-40 mm.
  max_width_m: 0.08
  max_force_n: 70.0
  # Fastest change of the width in the simulation, m/s (a command may ask for
  # less; default 0.2).
  max_speed_m_s: 0.2
# Franka's documented "ready" pose.
home_q_rad: [0.0, -0.785398163, 0.0, -2.356194490, 0.0, 1.570796327, 0.785398163]
