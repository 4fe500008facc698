# A flat pane. Pane frame: mid-surface is local XY, thickness along local Z.
string id
geometry_msgs/Pose pose      # pane frame in the world frame (m, quaternion)
float64[] outline_xy         # outer ring, packed x0,y0,x1,y1,... in the pane frame (m); any orientation
float64[] holes_xy           # all hole rings, packed x,y pairs, pane frame (m)
uint32[] hole_offsets        # start index (in points, not floats) of each hole in holes_xy
float64 thickness            # m
Material material
bool framed                  # held in a frame along its edge (favours concentric cracks)
