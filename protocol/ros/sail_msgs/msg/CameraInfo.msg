# Per camera: intrinsics and the optical frame's pose at capture.
string camera
int64 tick
float64 stamp_s
uint32 width
uint32 height
float64 fx
float64 fy
float64 cx
float64 cy
float64 near_m
float64 far_m
float64[3] position_m  # optical frame (z forward, x right, y down) in the world
float64[4] orientation_xyzw
string attached_to  # "robot/link", or empty for a fixed camera
