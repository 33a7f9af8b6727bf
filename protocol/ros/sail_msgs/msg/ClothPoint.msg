# A corner of a cloth, named "<cloth>/<corner>" (c00, c10, c01, c11).
string name
float64[3] position_m  # world
float64[3] velocity_m_s  # world
