# Per world, latched: what a client needs to control its robots
# without the server's files. Published once when the world starts
# serving; it never changes while it serves.
string name  # as in the URDF; the order of RobotState_.q_rad
float64 lower_rad  # position limits (m for a prismatic joint)
float64 upper_rad
float64 velocity_rad_s  # |qd| bound
float64 effort_nm  # |tau| bound: a command with a larger torque is rejected
