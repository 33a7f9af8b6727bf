# Test robot: the Franka Panda described without a gripper (its finger
# joints are in the URDF but nobody drives them), for the gripperless paths
# of the command checks and the world description. Units: SI (m, rad).
name: panda_without_hand_control
urdf: ../../../../robots/franka_panda/franka_panda.urdf
base_link: panda_link0
ee_link: panda_hand_tcp
home_q_rad: [0.0, -0.785398163, 0.0, -2.356194490, 0.0, 1.570796327, 0.785398163]
