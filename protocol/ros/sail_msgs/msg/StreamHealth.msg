# One stream's measured latency and losses, from the side that
# publishes it. Streams: "<robot>/state" (age of the delivered state:
# the tick it asks for minus its measurement stamp), "<robot>/command"
# and "<robot>/gripper" (sensing to actuation), "<camera>/image" (age
# of a frame: publication, or on the client arrival, minus capture),
# "<robot>/state_interarrival" (client, wall clock between new
# states) and "inference" (client, wall clock per policy inference).
string stream
float64 latency_median_s  # over the newest samples; 0 without any
float64 latency_p99_s
float64 latency_max_s
uint64 samples  # since the episode's reset
uint64 dropped  # lost (injected drops, sequence gaps)
