# Per camera: one rendered frame as a fixed-size message, on the camera's
# image_chunk topic (cameras of up to 640x480). It has no string and no
# unbounded array, so over shared memory it can be written and read in place.
# Names are NUL-terminated and zero-padded; the frame is the first `size`
# bytes of `data`.
byte[64] camera
uint32 episode
int64 tick
float64 stamp_s  # sim time of the capture
uint64 seq  # per camera, from 1; a gap is a dropped frame
uint32 width
uint32 height
byte[16] encoding  # "rgb8" (row-major, top row first), "jpeg" or "png"
uint32 size  # bytes of data that hold the frame
byte[1000000] data
