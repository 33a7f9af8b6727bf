string robot  # the name in its topics
string model  # the robot model (franka_panda, ur5e)
string base_link  # root of the controlled chain
string tool_link  # the frame RobotState_.ee_* report
JointDescription[] joints
float64[3] base_position_m  # base_link in the world
float64[4] base_orientation_xyzw
float64 gripper_max_width_m  # 0 without a gripper
float64 gripper_max_force_n
float64 gripper_max_speed_m_s  # a command's gripper_speed_m_s is at most this
string urdf_path  # where the server read it (its host's file system)
string urdf  # the URDF text; meshes are named relative to urdf_path
