# A strip of marks on a board (a line on a whiteboard), named as in the world
# file: where it lies and how much of it is left.
string name
float64[3] start_m  # world, on the board's top face
float64[3] end_m  # world
float64 width_m
float64 remaining  # the fraction of its cells still marked, [0, 1]
