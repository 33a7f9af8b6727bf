string world
float64[3] gravity_m_s2  # in the world frame
float64 physics_dt_s  # as in EpisodeStatus_
int32 control_period_ticks
float64 command_timeout_s  # the watchdog (docs/dds.md)
bool lockstep  # false: real time
RobotDescription[] robots
string[] cameras  # names, as in rt/<world>/<camera>/image
string[] objects  # names, as in ObjectStates_
string[] joints  # articulated joints, as in ObjectStates_.joints
string[] cloth_points  # as in ObjectStates_.cloth_points
string[] marks  # as in ObjectStates_.marks
