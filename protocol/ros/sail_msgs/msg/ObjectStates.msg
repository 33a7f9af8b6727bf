# Per world: privileged object poses, for low-dimensional policies.
int64 tick
float64 stamp_s
ObjectState[] objects
