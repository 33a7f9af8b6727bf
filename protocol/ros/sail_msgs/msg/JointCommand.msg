# Per robot: torques for one tick (held for control_period_ticks).
string robot
int64 tick  # the tick it is meant for (lockstep answers the state's tick)
uint64 seq
float64 stamp_s  # stamp_s of the RobotState_ it answers: 0 <= stamp_s <= tick * physics_dt_s
float64[] tau_nm
float64 gripper_width_m
float64 gripper_speed_m_s
float64 gripper_force_n
