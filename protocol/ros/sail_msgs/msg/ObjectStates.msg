# Per world: privileged object poses, for low-dimensional policies, the
# articulated fixtures' joints, the cloths' corners and the boards' marks
# (each empty in a world without).
int64 tick
float64 stamp_s
ObjectState[] objects
ArticulatedJoint[] joints
ClothPoint[] cloth_points
Mark[] marks
