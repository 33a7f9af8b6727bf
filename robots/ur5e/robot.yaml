# Universal Robots UR5e with a parallel-jaw gripper (Robotiq 2F-85 figures). Units: SI (m, rad).
name: ur5e
urdf: ur5e.urdf
base_link: base_link
ee_link: gripper_tcp
gripper:
  joints: [gripper_left_finger_joint, gripper_right_finger_joint]
  max_width_m: 0.085
  max_force_n: 235.0
  # Fastest change of the width in the simulation, m/s (a command may ask for
  # less; default 0.2).
  max_speed_m_s: 0.2
# Elbow up, tool pointing down, 0.49 m out along -x of the DH base frame, 0.34 m up.
home_q_rad: [0.0, -1.570796327, 1.570796327, -1.570796327, -1.570796327, 0.0]
