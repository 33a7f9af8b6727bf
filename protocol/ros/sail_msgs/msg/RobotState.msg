# Per robot: what a real robot's state stream reports.
string robot
uint32 episode  # counts resets: states of an earlier episode are stale
int64 tick  # the tick whose command this state asks for
float64 stamp_s  # sim time of the measurement
float64[] q_rad
float64[] qd_rad_s
float64[] tau_nm  # torques applied over the last tick
float64[3] ee_position_m  # tool frame in the world
float64[4] ee_orientation_xyzw
float64[6] ee_twist  # [v (m/s); w (rad/s)] in the world
float64 gripper_width_m
float64 gripper_setpoint_m
bool safe_stop  # the server is holding the robot
