"""The sim's reading of a ShardArray: one conversion of the packed arrays, a view per shard, the same meshes."""

import numpy as np
from glass_fracture_api import shards_from_msg

from glass_fracture_node.contacts import contact_msg
from glass_fracture_node.convert import contact_from_msg, result_to_msg
from glass_fracture_node.core import run
from glass_sim_node.convert import shard_set_from_msg


def test_shard_meshes_are_the_messages_per_shard(materials):
    msg = contact_msg(speed=12.0)
    result = run(contact_from_msg(msg, materials), {"radials": 8.0, "concentrics": 3.0})
    shards_msg = result_to_msg(msg, result)
    shards = shard_set_from_msg(shards_msg)
    data = shards_from_msg(shards_msg)
    assert len(shards.meshes) == len(data) == len(result.shards) > 10
    for (v, t, k), (v0, t0, k0) in zip(shards.meshes, data.meshes()):
        assert v.dtype == np.float64 and t.dtype == np.int64
        np.testing.assert_array_equal(v, v0.astype(np.float64))
        np.testing.assert_array_equal(t, t0.astype(np.int64))
        np.testing.assert_array_equal(k, k0)
        assert t.max() < len(v)                   # local to the shard, as the world expects
