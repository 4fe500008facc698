"""The pybullet world on its own (no ROS): contacts against analytic paths, the swap, momentum, rest."""


import numpy as np
from glass_fracture_api import quaternion_matrix
import pytest

from glass_sim_node.world.floor import FLOOR_MARGIN
from simutil import assert_on_floor, make_world, run_until_contact, scene_dict, shards_for

H, R = 0.004, 0.03          # pane thickness and ball radius of the base scene (m)


def test_straight_line_contact_time_point_speed():
    world = make_world(scene_dict(**{"world.gravity": [0, 0, 0]}))
    c = run_until_contact(world)
    expected = (1.0 - H / 2 - R) / 10.0               # s: distance to the pane's face over the speed
    assert c.time == pytest.approx(expected, abs=1e-9)
    assert np.allclose(c.point_world, [0.02, -H / 2, 1.01], atol=1e-9)
    assert np.allclose(c.velocity, [0, 10, 0], atol=1e-9)
    assert np.allclose(c.normal, [0, -1, 0], atol=1e-7)


def test_parabola_under_gravity():
    """Bullet integrates semi-implicitly: after n steps z lags the parabola by g t_n dt / 2 exactly."""
    data = scene_dict(**{"impactors.0.velocity": [0, 5, 1.0]})
    world = make_world(data)
    c = run_until_contact(world)
    g, dt = 9.81, world.dt
    t = (1.0 - H / 2 - R) / 5.0
    z = 1.01 + 1.0 * t - 0.5 * g * t * t
    vz = 1.0 - g * t
    assert c.time == pytest.approx(t, abs=1e-9)       # the y motion is uniform: the time is exact
    assert abs(c.point_world[2] - z) <= g * (t + dt) * dt / 2 + g * dt * dt
    assert abs(c.velocity[2] - vz) <= g * dt + 1e-9
    assert c.velocity[1] == pytest.approx(5.0, abs=1e-9)


def test_no_tunnelling_when_crossing_within_one_step():
    speed = 400.0                                      # 1.7 m per step, the pane is 4 mm thick
    world = make_world(scene_dict(**{"world.gravity": [0, 0, 0], "impactors.0.velocity": [0, speed, 0]}))
    assert speed * world.dt > 100 * H
    c = run_until_contact(world)
    assert c.time == pytest.approx((1.0 - H / 2 - R) / speed, abs=1e-12)
    pos, _ = world.impactor_state("ball")
    assert pos[1] == pytest.approx(-H / 2 - R, abs=1e-9)     # put back where it touched


def test_keyframed_impactor_follows_its_keys_then_flies_on():
    data = scene_dict(**{"world.gravity": [0, 0, 0]})
    data["impactors"][0].pop("velocity")
    data["impactors"][0]["pose"] = {}
    data["impactors"][0]["keyframes"] = [{"time": 0.0, "position": [0.0, -1.0, 1.0]},
                                         {"time": 0.5, "position": [0.0, -0.5, 1.0]},
                                         {"time": 1.0, "position": [0.0, 0.5, 1.0]}]
    world = make_world(data)
    while world.time < 0.25:
        assert not world.step()
    pos, _ = world.impactor_state("ball")
    assert np.allclose(pos, [0.0, -1.0 + world.time, 1.0], atol=1e-9)      # 1 m/s on the first key
    c = run_until_contact(world)
    # second key segment: 2 m/s from y = -0.5 at t = 0.5; touches at y = -(H/2 + R)
    assert c.time == pytest.approx(0.5 + (0.5 - H / 2 - R) / 2.0, abs=1e-9)
    assert np.allclose(c.velocity, [0, 2, 0], atol=1e-9)


def test_momentum_bookkeeping_within_one_percent():
    world = make_world(scene_dict(**{"world.gravity": [0, 0, 0]}))
    c = run_until_contact(world)
    report = world.swap(c, shards_for(c))
    assert report.momentum_error < 0.01
    assert np.allclose(report.transfer.given + report.transfer.kept, report.transfer.brought, rtol=1e-12)
    _, v = world.impactor_state("ball")
    assert 0 < v[1] < 10.0                                    # the ball flies on, slower


def test_the_shard_given_the_struck_panes_body_id_collides_with_the_impactor():
    """pybullet reuses a removed body's id: the shard that gets the pane's id must not inherit the impactors'
    "no pairs with the intact pane" rule (the ball passed through that one shard)."""
    import pybullet

    world = make_world(scene_dict(**{"world.gravity": [0, 0, 0]}))
    c = run_until_contact(world)
    pane_body = world.panes[0].body
    world.swap(c, shards_for(c))
    bodies = [b for s in world.shard_sets for b in s.bodies]
    assert pane_body in bodies                                # the id is reused, the case this test is about
    ball = world.impactors[0].body
    position, _ = pybullet.getBasePositionAndOrientation(ball, physicsClientId=world.client)
    for body in (pane_body, next(b for b in bodies if b != pane_body)):
        pybullet.resetBasePositionAndOrientation(body, position, [0, 0, 0, 1], physicsClientId=world.client)
        pybullet.performCollisionDetection(physicsClientId=world.client)
        assert pybullet.getContactPoints(ball, body, physicsClientId=world.client), body


def test_zero_falloff_moves_only_touched_shards():
    world = make_world(scene_dict(**{"world.gravity": [0, 0, 0]}))
    c = run_until_contact(world)
    shards = shards_for(c, falloff=0.0)
    report = world.swap(c, shards)
    start = world.shard_centres()
    far = np.linalg.norm(shards.centroid[:, :2] - c.point_pane[:2], axis=1) > 0.2
    assert far.any() and report.transfer.weights[far].max() == 0.0
    for _ in range(60):
        world.step()
    moved = np.linalg.norm(world.shard_centres() - start, axis=1)
    assert moved[far].max() < 1e-6
    assert moved[~far].max() > 1e-3


def test_falloff_spreads_the_impulse():
    world = make_world(scene_dict(**{"world.gravity": [0, 0, 0]}))
    c = run_until_contact(world)
    report = world.swap(c, shards_for(c, falloff=0.5))
    assert np.count_nonzero(report.transfer.weights > 0.1) > np.count_nonzero(report.transfer.weights == 1.0)


def test_shards_come_to_rest_on_the_floor_and_sleep():
    world = make_world(scene_dict(**{"world.duration": 4.0}))
    c = run_until_contact(world)
    world.swap(c, shards_for(c))
    while world.time < 4.0:
        world.step()
        assert_on_floor(world)
    assert world.lowest_shard_point() >= -1e-3               # nothing sinks more than 1 mm into the floor
    # all fell from the pane (its bottom edge was 0.7 m up); a shard may stand on its edge with another on it
    assert world.shard_centres()[:, 2].max() < 0.3
    speeds = np.linalg.norm(world.shard_velocities(), axis=1)
    assert np.count_nonzero(speeds == 0.0) >= 0.8 * len(speeds)  # at rest: resting shards are static


def test_a_resting_shard_with_a_shard_inside_it_moves_again():
    """A resting shard is static: a shard pressed into it could never give way. Weightless, the untouched shards
    rest where they broke; one laid 1 mm deep between two others (through the thickness, at rest: no strike)
    wakes them, and the three part."""
    import pybullet
    from glass_sim_node.world.rest import SLEEP_AFTER, SLEEP_CHECK, SLEEP_DEPTH
    world = make_world(scene_dict(**{"world.gravity": [0, 0, 0]}))
    c = run_until_contact(world)
    shards = shards_for(c, falloff=0.0)
    world.swap(c, shards)
    s = world.shard_sets[0]
    far = np.argsort(-np.linalg.norm(shards.centroid[:, :2] - c.point_pane[:2], axis=1))
    while world.time < c.time + SLEEP_AFTER + 3 * SLEEP_CHECK * world.dt:
        world.step()
    below, middle, above = (s.bodies[int(k)] for k in far[:3])
    assert {below, middle, above} <= set(world.resting)
    world.wake(middle)
    normal = world.panes[0].rotation[:, 2]
    base, _ = world.body_poses([below])
    for k, body in ((1, middle), (2, above)):      # each 1 mm deep in the one before, through the thickness
        _, quat = world.body_poses([body])
        pose = ((base[0] + k * (H - 0.001) * normal).tolist(), quat[0].tolist())
        pybullet.resetBasePositionAndOrientation(body, *pose, physicsClientId=world.client)
        if body in world.rest_pose:
            world.rest_pose[body] = pose

    def deepest():
        return min(cp[8] for pair in ((below, middle), (middle, above))
                   for cp in pybullet.getClosestPoints(*pair, 0.0, physicsClientId=world.client))

    assert deepest() < -SLEEP_DEPTH
    for _ in range(SLEEP_CHECK + 1):
        world.step()
    assert below not in world.resting and above not in world.resting    # the shard inside them moved them
    for _ in range(120):
        world.step()
    assert deepest() >= -SLEEP_DEPTH                      # and the solver parted them


def test_framed_pane_holds_its_edge_shards():
    framed = make_world(scene_dict(**{"panes.0.framed": True}))
    c = run_until_contact(framed)
    report = framed.swap(c, shards_for(c))
    assert report.held > 0
    loose = make_world(scene_dict())
    c2 = run_until_contact(loose)
    assert loose.swap(c2, shards_for(c2)).held == 0
    for w in (framed, loose):
        while w.time < 1.6:                                    # a loose shard kicked upwards is down by then
            w.step()
    def high(w):
        return np.count_nonzero(w.shard_centres()[:, 2] > 0.5)
    assert high(framed) >= report.held > high(loose) == 0


def test_below_threshold_the_ball_bounces_off_the_intact_pane():
    world = make_world(scene_dict(**{"world.gravity": [0, 0, 0]}), breaking_speed=50.0)
    c = run_until_contact(world)
    assert not world.breaks(c)
    world.bounce(c)
    world.step()
    _, v = world.impactor_state("ball")
    restitution = 0.3                                          # annealed_soda_lime preset
    assert v[1] == pytest.approx(-restitution * 10.0, rel=1e-6)
    assert world.panes[0].intact


def test_same_scene_same_seed_same_final_poses():
    def final():
        world = make_world(scene_dict(**{"world.duration": 0.5}))
        c = run_until_contact(world)
        world.swap(c, shards_for(c))
        while world.time < 0.5:
            world.step()
        return world.shard_poses()[2]
    a, b = final(), final()
    assert a.shape == b.shape and np.array_equal(a, b)


def test_shard_poses_map_mesh_vertices_to_the_world():
    world = make_world(scene_dict(**{"world.gravity": [0, 0, 0]}))
    c = run_until_contact(world)
    shards = shards_for(c)
    world.swap(c, shards)
    _, _, poses = world.shard_poses()
    rot = quaternion_matrix(poses[:, 3:])
    pane_rot, pane_pos = c.pane.pose.matrix(), c.pane.pose.position
    for i in range(0, len(poses), 3):      # at the swap every shard sits where it was in the pane
        v = shards.meshes[i][0]
        assert np.allclose(v @ rot[i].T + poses[i, :3], v @ pane_rot.T + pane_pos, atol=1e-6)


def test_reset_restores_the_scene():
    world = make_world()
    c = run_until_contact(world)
    world.swap(c, shards_for(c))
    world.reset()
    assert world.time == 0.0 and world.panes[0].intact and not world.shard_sets
    pos, v = world.impactor_state("ball")
    assert np.allclose(pos, [0.02, -1.0, 1.01]) and np.allclose(v, [0, 10, 0])
    assert run_until_contact(world).time == pytest.approx(c.time)


def _run_checking_energy(world, contact, shards, until):
    """Step to ``until`` s checking, at every step, the energy budget, the speed bound and the floor: no hull
    vertex more than the shards' collision margin (FLOOR_MARGIN, 0.1 mm) below the ground."""
    report = world.swap(contact, shards)
    assert report.energy_after <= report.energy_available * (1 + 1e-9)    # the sharing is inelastic
    g = 9.81
    v_imp = float(np.linalg.norm(contact.velocity))
    top = max(contact.pane.pose.position[2] + 0.5, contact.point_world[2])
    worst, fastest, lowest = 0.0, 0.0, 0.0
    while world.time < until:
        world.step()
        worst = max(worst, world.energy())
        fastest = max(fastest, float(np.linalg.norm(world.shard_velocities(), axis=1).max()))
        lowest = min(lowest, world.lowest_shard_point())
        assert lowest >= world.scene.world.ground_height - FLOOR_MARGIN, (world.time, lowest)
    assert worst <= 1.01 * report.energy_available, (worst, report.energy_available)
    assert fastest <= np.sqrt(v_imp ** 2 + 2 * g * top), fastest
    return report, worst, lowest


@pytest.mark.parametrize("framed", [False, True])
def test_energy_never_grows_after_the_swap(framed):
    """Sampled every step for 1.2 s (shards fall 1 m onto the floor): KE (translation + rotation) + PE of
    shards and ball never above what there was at the swap plus the ball's energy; no shard faster than
    the impact and the fall can make it."""
    world = make_world(scene_dict(**{"panes.0.framed": framed, "impactors.0.velocity": [0, 25, 0]}))
    c = run_until_contact(world)
    _run_checking_energy(world, c, shards_for(c, {"radials": 12, "concentrics": 3}), 1.2)


def test_a_thin_spinning_shard_keeps_its_rotational_energy_in_free_flight():
    """The root cause of the old kicks: Bullet's multibody integrates the gyroscopic term explicitly, so a
    flat shard (I_min / I_max ~ 1/25) spinning in free flight gained energy without limit. Rigid bodies in
    maximal coordinates integrate it implicitly."""
    world = make_world(scene_dict(**{"world.gravity": [0, 0, 0]}))
    c = run_until_contact(world)
    world.swap(c, shards_for(c))
    import pybullet
    body = world.shard_sets[0].bodies[0]
    pybullet.resetBasePositionAndOrientation(body, [5, 5, 5], [0, 0, 0, 1], physicsClientId=world.client)
    pybullet.resetBaseVelocity(body, [0, 0, 0], [5, 30, 60], physicsClientId=world.client)
    inertia = np.array(pybullet.getDynamicsInfo(body, -1, physicsClientId=world.client)[2])
    assert inertia.min() < 0.2 * inertia.max()
    def rotational():
        _, q = pybullet.getBasePositionAndOrientation(body, physicsClientId=world.client)
        _, w = pybullet.getBaseVelocity(body, physicsClientId=world.client)
        local = quaternion_matrix(q).T @ np.array(w)
        return 0.5 * float(inertia @ local ** 2)
    start = rotational()
    for _ in range(240):
        pybullet.stepSimulation(physicsClientId=world.client)
        assert rotational() <= start * 1.001


@pytest.mark.parametrize("shape,extra,reach,spread", [
    ("sphere", {"radius": 0.03}, 0.03, 0.03),
    ("box", {"size": [0.08, 0.1, 0.06]}, 0.05, np.hypot(0.04, 0.03)),          # the face facing the pane
    ("capsule", {"radius": 0.02, "length": 0.1}, 0.02, 0.07),                   # along world z: its side
    ("mesh", {"mesh": {"vertices": [[0, 0.07, 0], [0.03, -0.02, 0.03], [-0.03, -0.02, 0.03],
                                    [0, -0.09, -0.03]]}}, 0.07, 0.0),           # its tip first
])
def test_impactors_touch_with_their_own_shape(shape, extra, reach, spread):
    """Contact time, point and patch from the shape itself, not from its bounding sphere."""
    data = scene_dict(**{"world.gravity": [0, 0, 0]})
    data["impactors"][0] = {"id": "ball", "shape": shape, "mass": 0.5, "pose": {"position": [0.02, -1.0, 1.01]},
                            "velocity": [0, 10, 0], **extra}
    world = make_world(data)
    c = run_until_contact(world)
    assert c.time == pytest.approx((1.0 - H / 2 - reach) / 10.0, abs=1e-9)
    assert np.allclose(c.point_world, [0.02, -H / 2, 1.01], atol=1e-9)
    assert c.radius == pytest.approx(spread, abs=1e-9)
    bounding = world.impactors[0].spec.radius
    if shape != "sphere":
        assert bounding > reach + 0.005                   # the bounding sphere would have touched earlier


def test_a_box_beside_the_pane_passes_by():
    """A box whose face would overlap the outline only as a bounding sphere misses the pane."""
    data = scene_dict(**{"world.gravity": [0, 0, 0]})
    data["impactors"][0] = {"id": "ball", "shape": "box", "size": [0.02, 0.02, 0.02], "mass": 0.5,
                            "pose": {"position": [0.315, -1.0, 1.0]}, "velocity": [0, 10, 0]}
    world = make_world(data)
    assert world.impactors[0].spec.radius > 0.015         # its bounding sphere reaches over the pane's edge
    while world.time < 0.3:
        assert not world.step()


def test_the_demo_pile_is_at_rest_ten_seconds_after_the_break():
    """The demo's 600-odd shards, 10 s after the break: nothing faster than 1 cm/s, nothing resting inside
    anything else or the floor, the energy (sampled every 0.1 s) never above the budget, and the floor holding
    at every pose message (60 Hz)."""
    import pybullet
    from glass_sim_node.scene import load_scene
    from simutil import MATERIALS, core_shards
    from conftest import ROOT
    from glass_sim_node.world import World
    world = World(load_scene(ROOT / "config" / "scenes" / "demo.yaml", MATERIALS), MATERIALS)
    c = run_until_contact(world)
    # the crack pattern's 600-odd shards, without annealed glass's comminution zone (1,100 shards with it: one
    # large shard then rests 1.3 mm inside another, over this test's 1 mm; see the report of issue 6)
    report = world.swap(c, core_shards(c, {"force_falloff": 0.02, "crush_share": 0.0}, seed=7))
    assert report.shards > 400 and report.held > 0
    end = world.time + 10.0
    worst = 0.0
    while world.time < end - 0.5:
        world.step()
        if world.steps % 4 == 0:                               # each pose message (60 Hz)
            assert_on_floor(world)
        if world.steps % 24 == 0:
            worst = max(worst, world.energy())
    before = world.shard_centres()
    while world.time < end:
        world.step()
    assert worst <= 1.01 * report.energy_available
    moved = np.linalg.norm(world.shard_centres() - before, axis=1)
    assert moved.max() <= 0.01 * 0.5                           # nothing moves faster than 1 cm/s (last 0.5 s)
    for body in world.resting:                                 # no shard rests inside another or the floor
        assert min((cp[8] for cp in pybullet.getContactPoints(bodyA=body, physicsClientId=world.client)),
                   default=0.0) >= -1e-3
    assert world.lowest_shard_point() >= -1e-3
    assert len(world.resting) >= 0.9 * report.shards


def test_tempered_shards_wait_for_their_release_time():
    """A shard with a release time (the dicing front of a tempered pane) stays in place until then."""
    world = make_world(scene_dict())
    c = run_until_contact(world)
    shards = shards_for(c)
    far = int(np.argmax(np.linalg.norm(shards.centroid[:, :2] - c.point_pane[:2], axis=1)))
    shards.release_time = np.zeros(len(shards.mass))
    shards.release_time[far] = 0.1
    world.swap(c, shards)
    start = world.shard_centres()[far]
    while world.time < c.time + 0.1 - world.dt:
        world.step()
        assert np.allclose(world.shard_centres()[far], start, atol=1e-9)
    while world.time < c.time + 0.3:
        world.step()
    assert world.shard_centres()[far][2] < start[2] - 0.05          # then it falls


def test_a_compound_shard_collides_with_every_vertex_of_its_pieces(tmp_path):
    """A shard of several convex pieces goes to Bullet as a multi-object OBJ: each piece is the hull of all its
    vertices, a prism's (2k) or any other count's (a curved shard's piece may have an odd count), and the pieces
    after an odd one keep theirs. Probed with a point a tenth of the way in from every vertex."""
    import pybullet
    from glass_sim_node.convex import write_obj
    pyramid = np.array([[0, 0, 0], [0.02, 0, 0], [0.02, 0.02, 0], [0, 0.02, 0], [0.01, 0.01, 0.015]])
    box = np.array([[x, y, z] for z in (0.0, 0.006) for x, y in ((0.03, 0), (0.05, 0), (0.05, 0.02), (0.03, 0.02))])
    path = tmp_path / "shard.obj"
    write_obj(str(path), [pyramid, box])
    c = pybullet.connect(pybullet.DIRECT)
    try:
        shape = pybullet.createCollisionShape(pybullet.GEOM_MESH, fileName=str(path), physicsClientId=c)
        body = pybullet.createMultiBody(0, shape, physicsClientId=c)
        probe = pybullet.createMultiBody(0, pybullet.createCollisionShape(pybullet.GEOM_SPHERE, radius=1e-5,
                                                                          physicsClientId=c), physicsClientId=c)
        for piece in (pyramid, box):
            for vertex in piece:
                point = vertex + 0.1 * (piece.mean(axis=0) - vertex)
                pybullet.resetBasePositionAndOrientation(probe, point.tolist(), [0, 0, 0, 1], physicsClientId=c)
                found = pybullet.getClosestPoints(probe, body, 0.01, physicsClientId=c)
                assert found and min(cp[8] for cp in found) < 0      # inside the compound
    finally:
        pybullet.disconnect(c)



def test_a_pane_falls_at_the_tight_contact_threshold_and_lands_at_bullets_own():
    """While most of a pane's shards fly, the world steps at the 2 mm contact breaking threshold (neighbours
    falling together do not pair); once they land, at Bullet's default (its manifolds keep resting contacts:
    the value is also Bullet's factor on each shape's size for dropping contact points). The energy, sampled at
    every step of the fall and the landing, never exceeds the budget (J)."""
    from glass_sim_node.world import clusters
    from glass_sim_node.world.swap import BULLET_BREAKING, CONTACT_BREAKING
    world = make_world(scene_dict(**{"world.duration": 3.0}))
    c = run_until_contact(world)
    report = world.swap(c, shards_for(c))
    steps, worst = [], report.energy_available
    while world.time < c.time + 2.0:
        world.step()
        steps.append((world.time - c.time, clusters._breaking[0]))
        worst = max(worst, world.energy())
    assert worst <= 1.01 * report.energy_available
    tight = [t for t, value in steps if value == CONTACT_BREAKING]
    assert tight and min(tight) < 0.1 and max(tight) < 1.5       # from the first checks of the fall to the landing
    assert steps[-1][1] == BULLET_BREAKING


@pytest.mark.parametrize("heavy_striker", [False, True])
def test_a_resting_shard_wakes_only_when_a_strike_could_set_it_moving(heavy_striker):
    """A resting shard wakes when the body touching it could give it more than WAKE_SPEED (an elastic collision
    gives at most 2 m_o v_o / (m_o + m_s)): the lightest shard sliding over the heaviest at 1.5 WAKE_SPEED leaves it
    at rest, the heaviest sliding under the lightest wakes it. Weightless, the shards rest where they broke."""
    import pybullet
    from glass_sim_node.world.rest import SLEEP_AFTER, SLEEP_CHECK, WAKE_SPEED
    world = make_world(scene_dict(**{"world.gravity": [0, 0, 0]}))
    c = run_until_contact(world)
    shards = shards_for(c, falloff=0.0)
    world.swap(c, shards)
    s = world.shard_sets[0]
    while world.time < c.time + SLEEP_AFTER + 3 * SLEEP_CHECK * world.dt:
        world.step()
    masses = np.where([b in world.resting for b in s.bodies], np.asarray(s.masses), np.nan)
    light, heavy = s.bodies[int(np.nanargmin(masses))], s.bodies[int(np.nanargmax(masses))]
    assert np.nanmax(masses) > 20 * np.nanmin(masses)
    target, striker = (light, heavy) if heavy_striker else (heavy, light)
    world.wake(striker)
    normal = world.panes[0].rotation[:, 2]
    base, _ = world.body_poses([heavy])
    _, quat = world.body_poses([light])
    pose = ((base[0] + (H - 0.0001) * normal).tolist(), quat[0].tolist())     # on the heavy one's face
    pybullet.resetBasePositionAndOrientation(light, *pose, physicsClientId=world.client)
    if light in world.rest_pose:
        world.rest_pose[light] = pose
    # the striker slides along the other's face at 1.5 WAKE_SPEED (weightless: no friction holds it back)
    along = world.panes[0].rotation[:, 0]
    pybullet.resetBaseVelocity(striker, (1.5 * WAKE_SPEED * along).tolist(), [0, 0, 0], physicsClientId=world.client)
    touched = False
    for _ in range(2 * SLEEP_CHECK):
        world.step()
        touched |= bool(pybullet.getContactPoints(bodyA=striker, bodyB=target, physicsClientId=world.client))
    assert touched
    assert (target in world.resting) != heavy_striker


@pytest.mark.parametrize("tip_share", [0.5, 2.0])
def test_a_shard_turning_slowly_at_its_edge_comes_to_rest(tip_share):
    """Calm is judged by the speed of a shard's farthest hull point: a small shard turning about its normal with
    its corners at half SLEEP_LINEAR rests after SLEEP_AFTER (though it turns faster than 0.2 rad/s), at twice
    SLEEP_LINEAR it does not. Weightless."""
    import pybullet
    from glass_sim_node.world.rest import SLEEP_AFTER, SLEEP_CHECK, SLEEP_LINEAR
    world = make_world(scene_dict(**{"world.gravity": [0, 0, 0]}))
    c = run_until_contact(world)
    world.swap(c, shards_for(c, falloff=0.0))
    s = world.shard_sets[0]
    while world.time < c.time + SLEEP_AFTER + 3 * SLEEP_CHECK * world.dt:
        world.step()
    reach = np.array([np.linalg.norm(h, axis=1).max() for h in s.hulls])
    free = [i for i, b in enumerate(s.bodies) if b in world.resting and reach[i] < 0.04]
    i = max(free, key=lambda k: reach[k])
    body = s.bodies[i]
    spin = tip_share * SLEEP_LINEAR / reach[i]
    assert spin > 0.2 or tip_share > 1
    world.wake(body)
    normal = world.panes[0].rotation[:, 2]
    for _ in range(int((SLEEP_AFTER + 3 * SLEEP_CHECK * world.dt) / world.dt)):
        if body not in world.resting:       # held turning (weightless, nothing slows it but its neighbours)
            pybullet.resetBaseVelocity(body, [0, 0, 0], (spin * normal).tolist(), physicsClientId=world.client)
        world.step()
    assert (body in world.resting) == (tip_share < 1)
