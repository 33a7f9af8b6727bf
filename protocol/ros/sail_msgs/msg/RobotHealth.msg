string robot
bool safe_stop
string reason  # why it is held, empty when commanded
uint64 commands_accepted
uint64 commands_rejected
uint64 torques_clamped  # joint-ticks limited to the effort bound: 0 when served (a command beyond it is rejected)
# Sensing to actuation, as the server measured it: sim time at which
# a command started to act minus the stamp of the state it answered
# (injected delays, transport and client time in real time), over
# the recent commands; and samples lost to injected drops.
float64 actuation_latency_median_s
float64 actuation_latency_p99_s
float64 actuation_latency_max_s
uint64 states_dropped
uint64 commands_dropped
