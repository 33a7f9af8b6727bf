# Per world: privileged object poses, for low-dimensional policies, the
# articulated fixtures' joints and the cloths' corners (each empty in a world
# without).
int64 tick
float64 stamp_s
ObjectState[] objects
ArticulatedJoint[] joints
ClothPoint[] cloth_points
