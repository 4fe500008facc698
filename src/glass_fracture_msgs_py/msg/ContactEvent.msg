# The first contact between an impactor and a pane.
std_msgs/Header header       # stamp = sim time of contact, frame_id = world frame
uint64 contact_id            # unique per contact, echoed in ShardArray
Pane pane
string impactor_id
float64 impactor_mass        # kg
float64 impactor_radius      # m (bounding-sphere radius of the impactor)
geometry_msgs/Point point_world   # contact point in the world frame (m)
geometry_msgs/Point point_pane    # contact point in the pane frame (m); z ignored
geometry_msgs/Vector3 normal      # contact normal in the world frame, unit
geometry_msgs/Vector3 velocity    # impactor velocity relative to the pane, world frame (m/s)
uint64 seed                  # random seed of the pattern; 0 = derive from contact_id
