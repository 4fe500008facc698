# Poses of every shard and impactor in the world, packed. Each shard pose maps the pane-frame
# vertices of its mesh in the ShardArray of contact_id to the world: v_world = R(q) v_pane + t.
std_msgs/Header header       # stamp = sim time, frame_id = world frame
uint64[] contact_id          # per shard: the contact whose ShardArray holds its mesh
uint32[] shard_index         # per shard: its index in that ShardArray
float64[] poses              # per shard: tx, ty, tz (m), qx, qy, qz, qw
string[] impactor_ids
float64[] impactor_poses     # per impactor: x, y, z (m), qx, qy, qz, qw
