# A passive joint of an articulated fixture (a drawer's slide, a door's
# hinge), named "<articulation>/<joint>".
string name
float64 position  # m (prismatic) or rad (revolute)
float64 velocity  # m/s or rad/s
