string name
float64[3] position_m
float64[4] orientation_xyzw
float64[6] twist  # [v of CoM; w] in the world
