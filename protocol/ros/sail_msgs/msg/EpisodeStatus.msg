# Per world: the episode as the server judges it.
string world
uint64 last_request_id  # newest control request handled
byte state  # 0 idle, 1 running, 2 stopped, 3 succeeded, 4 timed out
uint32 episode  # the current episode (see RobotState_.episode)
uint64 seed
int64 tick
float64 time_s
float64 t_max_s
# The world's clock: a tick is physics_dt_s of sim time, and the
# robots are controlled (states published, commands taken) every
# control_period_ticks ticks, so tick k is at k * physics_dt_s s and
# the next control tick is k + control_period_ticks.
float64 physics_dt_s
int32 control_period_ticks
bool success
string message  # the last problem worth telling (bad request, rejected command)
RobotHealth[] robots
StreamHealth[] streams  # the server's view of every stream
