# Per world: the simulation clock, every 10 ticks.
string world
int64 tick
float64 sim_time_s
float64 real_time_factor  # sim seconds per wall second, measured
uint64 late_ticks  # real-time mode: ticks that started late
