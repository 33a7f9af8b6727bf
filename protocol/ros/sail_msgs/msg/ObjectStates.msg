# Per world: privileged object poses, for low-dimensional policies, and the
# articulated fixtures' joints (empty in a world without).
int64 tick
float64 stamp_s
ObjectState[] objects
ArticulatedJoint[] joints
