# One fracture parameter and where its value came from.
uint8 DERIVED=0   # computed from physics (material, thickness, impact)
uint8 DEFAULT=1   # documented heuristic default
uint8 OVERRIDE=2  # set by the artist (ROS parameter or per-request override)
float64 value
uint8 origin
