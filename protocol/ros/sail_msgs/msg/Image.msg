# Per camera: one rendered frame, for the sim time it claims.
string camera
uint32 episode
int64 tick
float64 stamp_s  # sim time of the capture
uint64 seq  # per camera, from 1; a gap is a dropped frame
uint32 width
uint32 height
string encoding  # "rgb8" (row-major, top row first), "jpeg" or "png", or "32FC1" (depth, metres)
byte[] data
