# Per client of a world: what it experienced, stream by stream.
string world
string client  # who reports (host/pid unless named); one writer each
uint32 episode
float64 time_s  # sim time of the newest state it has seen
StreamHealth[] streams
