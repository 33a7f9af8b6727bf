# Per robot: torques for one tick (held for control_period_ticks).
string robot
int64 tick  # the tick it is meant for (lockstep answers the state's tick)
uint64 seq
float64 stamp_s  # sim time the client computed it for
float64[] tau_nm
float64 gripper_width_m
float64 gripper_speed_m_s
float64 gripper_force_n
