"""Pre-fracture in the world (no ROS): the forecast contact, parked shard bodies, the swap that takes them."""

import time

import numpy as np
import pybullet

from glass_sim_node.world.parked import PARK_HEIGHT
from simutil import make_world, run_until_contact, scene_dict, shards_for

FRAMED = {"panes.0.framed": True, "impactors.0.velocity": [0, 10, 1.0]}


def _park(world, f, shards, share: float = 1.0) -> None:
    """Park ``share`` of the bodies, a few at a time as the node does in a step's spare time."""
    assert world.park(f, shards)
    n = len(shards.mass)
    while f.built < int(share * n):
        world.park_some(time.monotonic() + 2e-4)
    assert f.built >= int(share * n) and f.parked == f.built


def test_the_forecast_is_the_real_contact_bit_for_bit():
    world = make_world(scene_dict(**FRAMED))
    f = world.forecast(world.scene.impactors[0], 1.0)
    assert f is not None and f.contact.pane is world.scene.panes[0]
    real = run_until_contact(world)
    assert world.steps == f.step
    for name in ("time", "point_world", "point_pane", "normal", "velocity", "radius", "index"):
        assert np.array_equal(getattr(f.contact, name), getattr(real, name)), name
    assert world.forecast_for(real) is f and not f.void and not world.forecasts


def test_a_swap_with_parked_bodies_is_the_normal_swap():
    """Half the bodies parked ahead, the rest built at the swap: the same shards, momentum and energy to the bit
    as the swap that builds them all, the same poses and velocities, and no parked body left behind."""
    normal = make_world(scene_dict(**FRAMED))
    c = run_until_contact(normal)
    shards = shards_for(c)
    ahead = make_world(scene_dict(**FRAMED))
    f = ahead.forecast(ahead.scene.impactors[0], 1.0)
    _park(ahead, f, shards, 0.5)
    bodies = pybullet.getNumBodies(physicsClientId=ahead.client)
    anchors = sum(a is not None for a in f.anchors)              # the frame's, parked with the edge shards
    assert anchors > 0
    energy = ahead.energy()                                      # parked bodies are not in the world's budget
    c2 = run_until_contact(ahead)
    assert ahead.energy() < energy                               # the ball only: it fell a little
    taken = ahead.forecast_for(c2)
    a, b = normal.swap(c, shards), ahead.swap(c2, shards, parked=taken)
    assert a.shards == b.shards == len(shards.mass) and a.held == b.held > 0
    assert np.array_equal(a.measured_given, b.measured_given) and np.array_equal(a.measured_kept, b.measured_kept)
    assert a.energy_available == b.energy_available and a.energy_after == b.energy_after
    assert a.energy_after == normal.energy() and b.energy_after == ahead.energy()   # from the read-back, as read now
    assert taken.parked == 0                                     # every parked body went to the swap
    # the pane went, the shards built at the swap (the other half) and the frame's anchors came (those of the
    # parked half were parked with them: those the swap does not hold go a few at a time afterwards)
    assert bodies == pybullet.getNumBodies(physicsClientId=normal.client) - len(shards.mass) - a.held + 1 \
        + f.built + anchors
    while ahead.parking():
        ahead.park_some(time.monotonic() + 2e-4)
    assert pybullet.getNumBodies(physicsClientId=ahead.client) == pybullet.getNumBodies(physicsClientId=normal.client)
    for w in (normal, ahead):
        w.step()
    pa, pb = normal.shard_poses()[2], ahead.shard_poses()[2]
    assert np.allclose(pa, pb, rtol=0, atol=1e-12)
    assert np.allclose(normal.shard_velocities(), ahead.shard_velocities(), rtol=0, atol=1e-12)
    assert np.isclose(normal.energy(), ahead.energy(), rtol=1e-12)


def test_parked_bodies_wait_out_of_the_scene_and_come_back_as_built():
    """Every body parked: while parked each waits far above the scene on a spot of its own (no two bounds overlap,
    so no broadphase pairs among them) and touches nothing (the impactor's path to the contact is bit for bit
    that of a world with nothing parked); at the swap each is back where a body built there would be, with its
    velocity, to the bit; and the shards collide as built ones do (none falls through the floor, the same count
    of contact points as the normal swap after its first step)."""
    normal = make_world(scene_dict(**FRAMED))
    c = run_until_contact(normal)
    shards = shards_for(c)
    ahead = make_world(scene_dict(**FRAMED))
    f = ahead.forecast(ahead.scene.impactors[0], 1.0)
    _park(ahead, f, shards)
    assert f.complete and not ahead.parking()
    bounds = np.array([sum(pybullet.getAABB(b, physicsClientId=ahead.client), ()) for b in f.bodies])
    assert bounds[:, 2].min() >= PARK_HEIGHT
    bounds = bounds[np.argsort(bounds[:, 0])]
    assert np.all(bounds[1:, 0] > bounds[:-1, 3])                # apart along the row
    parked = set(f.bodies)
    assert not [cp for cp in pybullet.getContactPoints(physicsClientId=ahead.client) if {cp[1], cp[2]} & parked]
    c2 = run_until_contact(ahead)
    for name in ("time", "point_world", "velocity", "normal"):
        assert np.array_equal(getattr(c, name), getattr(c2, name)), name
    a, b = normal.swap(c, shards), ahead.swap(c2, shards, parked=ahead.forecast_for(c2))
    assert a.shards == b.shards and np.array_equal(a.measured_given, b.measured_given)
    assert np.array_equal(normal.shard_poses()[2], ahead.shard_poses()[2])
    assert np.array_equal(normal.shard_velocities(), ahead.shard_velocities())
    for w in (normal, ahead):
        w.step()
    assert len(pybullet.getContactPoints(physicsClientId=normal.client)) == \
        len(pybullet.getContactPoints(physicsClientId=ahead.client))
    while ahead.time < c2.time + 0.6:
        ahead.step()
    assert ahead.lowest_shard_point() > -0.005                  # on the floor, not through it
    assert ahead.shard_centres()[:, 2].min() < 0.5                # and they did fall that far


def test_a_deflected_impactor_discards_the_parked_bodies():
    """A box the forecast knows nothing of stands in the ball's path: the ball bounces off it, the forecast is
    void at that step, and its parked bodies are removed, a few per call, leaving the world as before."""
    data = scene_dict(**{"world.gravity": [0, 0, 0]})
    data["static"] = [{"id": "wall", "shape": "box", "size": [0.3, 0.05, 0.3],
                       "pose": {"position": [0.02, -0.5, 1.01]}}]
    world = make_world(data)
    bodies = pybullet.getNumBodies(physicsClientId=world.client)
    f = world.forecast(world.scene.impactors[0], 1.0)
    assert f is not None                                         # the shadow world has no wall
    probe = make_world(scene_dict(**{"world.gravity": [0, 0, 0]}))
    _park(world, f, shards_for(run_until_contact(probe)))
    assert pybullet.getNumBodies(physicsClientId=world.client) == bodies + f.built
    while world.time < 0.2 and not f.void:
        assert not world.step()
    assert "left the forecast path" in f.void and not world.forecasts and world.parking()
    while world.parking():
        world.park_some(time.monotonic() + 2e-4)
    assert pybullet.getNumBodies(physicsClientId=world.client) == bodies
    assert world.impactor_state("ball")[1][1] < 0                 # bounced back off the wall
    while world.time < 0.5:
        assert not world.step()                                  # and never reaches the pane
    assert world.panes[0].intact and not world.shard_sets


def test_a_contact_off_its_forecast_takes_the_normal_path():
    """The real contact must equal the forecast to rounding: 1 um off in the point voids it."""
    world = make_world(scene_dict())
    f = world.forecast(world.scene.impactors[0], 1.0)
    real = run_until_contact(world)
    real.point_pane = real.point_pane + [1e-6, 0, 0]
    assert world.forecast_for(real) is None
    assert "point off by 1e-06 m" in f.void


def test_no_forecast_beyond_the_horizon_or_through_the_floor():
    world = make_world(scene_dict())                             # contact at about 0.1 s
    assert world.forecast(world.scene.impactors[0], 0.05) is None
    low = make_world(scene_dict(**{"impactors.0.velocity": [0, 0.5, 0]}))     # lands 2 m before the pane
    assert low.forecast(low.scene.impactors[0], 5.0) is None
    assert not world.forecasts and not low.forecasts
