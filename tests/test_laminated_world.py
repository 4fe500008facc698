"""Laminated panes in the world: the interlayer's joints (sent by the fracture core) hold the broken pane as one
sagging sheet; overloaded joints tear and release their shards; a torn sheet releases the shards round the hole;
the energy never grows."""

import copy
import math

import numpy as np
import shapely

from glass_sim_node import laminate
from glass_sim_node.convert import laminate_from_msg
from glass_sim_node.world import ShardSet
from glass_fracture_msgs_py.msg import ShardArray

from simutil import add_pane, assert_on_floor, core_shards, make_world, run_until_contact, scene_dict

OVERRIDES = {"radials": 8, "concentrics": 2, "force_falloff": 0.02}
THICKNESS = 0.00676                      # m: 2 x 3 mm glass + 0.76 mm PVB (the `laminated` preset's make-up)
GAP = 5e-3                               # m: a holding joint's two ends stay this close
G = 9.81


def struck(speed: float, horizontal: bool = False, shards_hook=None):
    changes = {"panes.0.material": "laminated", "panes.0.thickness": THICKNESS, "panes.0.framed": True}
    if horizontal:                       # overhead glazing, struck from above
        changes.update({"panes.0.pose": {"position": [0, 0, 1.0], "rpy": [0, 0, 0]},
                        "impactors.0.pose": {"position": [0.02, 0.01, 1.3]}, "impactors.0.velocity": [0, 0, -speed]})
    else:
        changes["impactors.0.velocity"] = [0, speed, 0]
    world = make_world(scene_dict(**changes))
    contact = run_until_contact(world)
    shards = core_shards(contact, OVERRIDES, seed=11)
    if shards_hook is not None:
        shards_hook(shards)
    report = world.swap(contact, shards)
    return world, contact, shards, report


def simulate(world, seconds):
    """Step the world; return the largest energy seen (J), sampled every 4 steps (the pose rate at 240 Hz); the
    floor holds at every step."""
    top, end = world.energy(), world.time + seconds
    while world.time < end:
        world.step()
        assert_on_floor(world)
        if world.steps % 4 == 0:
            top = max(top, world.energy())
    return top


def free_shards(world):
    return np.array([b not in world.held for s in world.shard_sets for b in s.bodies])


def outlines(shards):
    """(n,) the shards' outlines in the pane plane (convex hulls of their vertices, m)."""
    return np.array([shapely.convex_hull(shapely.multipoints(v[:, :2])) for v, _, _ in shards.meshes])


def test_the_fracture_core_sends_joints_that_tie_the_laminate_into_one_sheet():
    world, contact, shards, _ = struck(10.0)
    world.close()
    joints = shards.joints
    assert shards.ply is not None and joints is not None and len(joints) > 0
    n = len(shards.meshes)
    bonded = np.unique(shards.bond_shard)
    # every shard that adheres to the sheet hangs from one connected network of joints
    group = np.zeros(n, np.int64)
    parent = list(range(n))

    def root(i):
        while parent[i] != i:
            i = parent[i]
        return i

    for a, b in zip(joints.a, joints.b):
        parent[root(a)] = root(b)
    group = np.array([root(i) for i in range(n)])
    assert len(set(group[bonded])) == 1
    assert np.all(joints.strength > 0) and np.all(joints.stiffness > 0) and np.all(joints.bending > 0)
    # pivots on the sheet's mid-plane; stretch limits are the PVB's elongation at break over a length that
    # stretches: the sheet's thickness (an overlap, shear) or a ply's (a crack bridge)
    assert np.allclose(joints.pivot[:, 2], shards.interlayer_z.mean(axis=1)[0])
    t_i = shards.interlayer_thickness
    h = float(np.diff(shards.ply_z, axis=1).min())
    assert np.all(np.isclose(joints.stretch_limit, 2.75 * t_i) | np.isclose(joints.stretch_limit, 2.75 * h))
    cross = shards.ply[joints.a] != shards.ply[joints.b]
    assert cross.sum() > len(joints) / 2                   # most joints tie the plies across the sheet
    assert np.all(joints.a < n) and np.all(joints.b < n) and np.all(joints.a != joints.b)


def test_monolithic_and_plain_shard_arrays_have_no_joints():
    """A ShardArray without laminate fields (another fracture service) keeps the monolithic defaults."""
    plain = ShardSet(1, [], np.zeros(0), np.zeros((0, 3)), np.zeros((0, 3, 3)), 0.0)
    assert laminate_from_msg(ShardArray(), plain).ply is None
    assert len(laminate.bonds(plain)) == 0
    world = make_world()
    c = run_until_contact(world)
    mono = core_shards(c, OVERRIDES, seed=11)
    assert mono.ply is None and len(laminate.bonds(mono)) == 0
    world.close()


def test_a_joint_holds_a_hanging_shard_at_its_static_stretch_and_never_gains_energy():
    """One shard hanging from a fixed one by a soft joint: it settles where the joint carries its weight,
    stretch m g / k (Hooke), and its energy (kinetic + potential + elastic) never grows."""
    dt, mass, k = 1.0 / 240.0, 0.02, 50.0            # 50 N/m: below the cap (10 m / dt^2 = 11,500 N/m)
    position = np.array([[0.0, 0.0, 0.0], [0.05, 0.0, 0.0]])
    rotation = np.stack([np.eye(3)] * 2)
    velocity, spin = np.zeros((2, 3)), np.zeros((2, 3))
    moment = mass * 0.05 ** 2 / 12
    inverse_mass, inverse_moments = np.array([0.0, 1.0 / mass]), np.array([[0.0] * 3, [1.0 / moment] * 3])
    ia, ib = np.array([0]), np.array([1])
    local_a, local_b = np.array([[0.05, 0.0, 0.0]]), np.array([[0.0, 0.0, 0.0]])   # pivot at the shard's centre
    warm, energies = None, []
    for _ in range(2400):
        step = laminate.implicit_step(position, rotation, velocity, spin, inverse_mass, inverse_moments, ia, ib,
                                      local_a, local_b, np.array([k]), dt, warm, gravity=(0.0, 0.0, -G))
        warm = np.concatenate([step.impulse, step.angular_impulse], axis=1)
        velocity[1] += step.dv[1] + np.array([0.0, 0.0, -G * dt])    # Bullet's step: forces, then positions
        position[1] += velocity[1] * dt
        stretch = position[1] - np.array([0.05, 0.0, 0.0])
        energies.append(0.5 * mass * velocity[1] @ velocity[1] + mass * G * position[1, 2]
                        + 0.5 * k * stretch @ stretch)
    assert abs(-position[1, 2] - mass * G / k) < 0.02 * mass * G / k
    assert np.all(np.diff(energies) < 1e-9)


def test_an_intact_laminate_holds_in_its_frame_and_nothing_detaches():
    world, contact, shards, report = struck(10.0)
    assert shards.interlayer_intact and report.bonds > 0
    joints = len(world.bond_joints)
    before = world.shard_centres().copy()
    top = simulate(world, 1.0)
    after = world.shard_centres()
    assert len(world.bond_joints) == joints                # no joint tore
    assert world.bond_gaps().max() < GAP                   # every tied shard stays with its neighbours
    moved = np.linalg.norm(after - before, axis=1)
    assert moved.max() < 0.3                               # nothing flew off
    assert after[:, 2].min() > 0.6                         # nothing fell to the floor (the pane's bottom at 0.7 m)
    assert top <= report.energy_available * 1.01
    world.close()


def test_a_broken_overhead_laminate_sags_in_its_frame_and_holds():
    """Overhead glazing (horizontal, framed) struck from above just hard enough to break it: the broken pane sags
    under its own weight by millimetres and hangs together. Bounds: more than a rigid plate's nothing, less than
    a membrane of the bare interlayer would (no glass, sag = L (3 q L / (64 E t))^(1/3) of a membrane under a
    uniform load q, from T = q L^2 / (8 sag) and the strain 8 sag^2 / (3 L^2))."""
    world, contact, shards, report = struck(6.0, horizontal=True)
    assert shards.interlayer_intact and report.bonds > 0
    joints = len(world.bond_joints)
    level = world.shard_centres()[:, 2].copy()
    free = free_shards(world)
    top, sags = world.energy(), []
    end = world.time + 1.5
    while world.time < end:
        world.step()
        if world.steps % 4 == 0:
            top = max(top, world.energy())
            sags.append(float((level - world.shard_centres()[:, 2])[free].max()))
    late = np.array(sags[len(sags) // 2:])               # the last 0.75 s
    span, q = 0.6, G * 2500.0 * 0.006                    # m; Pa, the glass's weight per area
    membrane = span * (3 * q * span / (64 * 3.0e6 * 0.00076)) ** (1 / 3)     # PVB E = 3 G = 3 MPa: 73 mm
    assert 1e-3 < late.min() and late.max() < membrane
    assert len(world.bond_joints) == joints              # it holds: no joint tore
    assert world.bond_gaps().max() < GAP
    assert world.shard_centres()[:, 2].min() > 0.9       # nothing fell out (the pane at 1.0 m)
    assert top <= report.energy_available * 1.01
    world.close()


def test_a_torn_laminate_releases_the_shards_round_the_hole():
    world, contact, shards, report = struck(30.0)
    assert not shards.interlayer_intact and len(shards.interlayer_hole)
    bodies = [b for s in world.shard_sets for b in s.bodies]
    free = np.array([b not in world.bonded for b in bodies])
    assert free.any() and not free.all()
    hole = shapely.Polygon(shards.interlayer_hole)
    assert np.all(shapely.distance(outlines(shards)[free], hole) < 0.05)      # the free shards are round the hole
    before = world.shard_centres().copy()
    top = simulate(world, 1.0)
    moved = np.linalg.norm(world.shard_centres() - before, axis=1)
    assert moved[free].max() > 0.3                         # released shards fly with the ball
    tied = np.array([b in world.bonded for b in bodies])
    assert tied.sum() > len(bodies) / 2 and world.bond_gaps().max() < GAP      # the rest of the sheet holds
    assert top <= report.energy_available * 1.01
    world.close()


def test_overloaded_joints_tear_and_release_their_shards():
    """The same overhead pane with joints a thousand times weaker than its shards' weight: they tear, and the
    shards they held fall out of the frame."""
    def weaken(shards):
        shards.joints = copy.deepcopy(shards.joints)
        shards.joints.strength[:] = 1e-3 * float(shards.mass.min()) * G
    world, contact, shards, report = struck(6.0, horizontal=True, shards_hook=weaken)
    assert report.bonds > 0
    top = simulate(world, 1.0)
    assert len(world.bond_joints) < report.bonds / 10                         # joints tore
    bodies = [b for s in world.shard_sets for b in s.bodies]
    fell = world.shard_centres()[:, 2] < 0.5
    released = np.array([b not in world.bonded and b not in world.held for b in bodies])
    assert fell.any() and np.all(released[fell])                              # the fallen ones were let go
    assert top <= report.energy_available * 1.01
    assert math.isfinite(top)
    world.close()


def test_two_laminated_panes_hang_on_sheets_of_their_own():
    data = scene_dict(**{"panes.0.material": "laminated", "panes.0.thickness": THICKNESS, "panes.0.framed": True})
    add_pane(data, "second", [2.0, 0, 1.0], ("ball2", [2.02, -1.3, 1.01]))
    world = make_world(data)
    reports = []
    while len(reports) < 2 and world.time < 3.0:
        for contact in world.step():
            reports.append(world.swap(contact, core_shards(contact, OVERRIDES, seed=11)))
    joints = [r.bonds for r in reports]
    assert len(joints) == 2 and min(joints) > 0 and len(world.bond_joints) == sum(joints)
    top = simulate(world, 0.5)
    assert len(world.bond_joints) >= 0.95 * sum(joints) and world.bond_gaps().max() < GAP
    assert world.shard_centres()[:, 2].min() > 0.6
    assert top <= reports[-1].energy_available * 1.01     # the last swap's budget holds the first sheet's energy
    world.close()
