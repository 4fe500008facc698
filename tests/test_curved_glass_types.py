"""Annealed and chemically strengthened glass on curved panes break by the flat pane's laws (issue 6 items 4 and 8,
issue 10): annealed glass's comminution zone is a geodesic disc of chips and the size distribution keeps the
published power law; chemically strengthened glass fragments over the whole surface with exponential areas
that collapse by their mean. Every shard is closed, the volumes fill the pane, the break is deterministic."""

import dataclasses
import math

import numpy as np
import pytest

from glass_fracture_node.core.curved import CurvedContact, CurvedPane
from glass_fracture_node.core.model import Contact, Pane
from glass_fracture_node.core.pipeline import run
from glass_fracture_node.core.surface import cylinder_section, sphere_globe, windshield

from conftest import square
from test_curved_types import BREAKS, LIBRARY, R_SIDE, all_closed, cylinder_geodesic, nearest
from test_glass_types import assert_exponential_areas, cumulative_exponent, ks_two

H = 0.006                                            # m: the flat annealed tests' 6 mm pane, struck by a baseball
BALL_MASS, BALL_RADIUS = 0.145, 0.0366


def window():
    """The benchmark's side window: a 1 m x 1 m section of a 1.2 m radius cylinder, 4 cm mesh."""
    return cylinder_section(R_SIDE, 1.0, 1.0, 0.04)


def struck(surface, material, h, speed, seed, xy=(0.07, 0.04), point=None, mass=BALL_MASS, radius=BALL_RADIUS,
           overrides=None):
    p, n = nearest(surface, xy, point)
    contact = CurvedContact(CurvedPane(surface, h, material), p + 0.5 * h * n, -speed * n, mass, radius, seed=seed)
    return contact, run(contact, {**BREAKS, **(overrides or {})})


def fills(result) -> bool:
    return math.isclose(float(result.shards.volume.sum()), result.layout.solid_volume, rel_tol=1e-6)


# -- annealed glass: the comminution zone -------------------------------------------------------------------

@pytest.fixture(scope="module")
def annealed_windows():
    glass = LIBRARY.get_preset("annealed_soda_lime")
    surface = window()
    return {(speed, seed): struck(surface, glass, H, speed, seed) for speed in (3.0, 10.0, 30.0) for seed in (1, 2)}


@pytest.mark.parametrize("speed", [3.0, 10.0, 30.0])
def test_curved_annealed_fragment_sizes_follow_the_published_power_law(annealed_windows, speed):
    """Cumulative exponent 0.5-1.0 over the small decade, as on the flat pane (Katsuragi, Sugino & Honjo,
    PRE 70, 065103, 2004; Linna, Astrom & Timonen, PRE 71, 015601, 2005)."""
    for seed in (1, 2):
        _contact, result = annealed_windows[speed, seed]
        areas = result.shards.area
        assert 0.5 <= cumulative_exponent(areas) <= 1.0, (speed, seed)
        assert 0.5 <= cumulative_exponent(areas, (H * H, 10 * H * H)) <= 1.0, (speed, seed)
        assert all_closed(result.shards) and fills(result)


def test_without_the_zone_the_curved_pane_misses_the_power_law():
    """The check can fail: the crack pattern alone is self-similar and its N(>A) barely falls at small sizes."""
    _contact, plain = struck(window(), LIBRARY.get_preset("annealed_soda_lime"), H, 10.0, 1,
                             overrides={"crush_share": 0.0})
    assert plain.pattern.crush_radius == 0.0
    assert cumulative_exponent(plain.shards.area) < 0.5


def test_the_curved_comminution_zone_is_a_geodesic_disc_of_chips_as_on_the_flat_pane(annealed_windows):
    contact, result = annealed_windows[10.0, 1]
    shards, params = result.shards, result.parameters
    radius = result.pattern.crush_radius
    assert params["crush_share"] == 2.5 and params["crush_fragment"] == H
    # the chips' distances from the impact along the glass (the cylinder's geodesics), not in a projection
    d = cylinder_geodesic(shards.centroid, contact.point)
    zone, beyond = np.count_nonzero(d < radius), np.count_nonzero(d >= radius)
    assert abs(zone - 2.5 * beyond) <= 0.25 * zone                    # crush_share chips per piece outside
    core = d < 0.25 * radius
    chips = d < radius - 0.02
    assert 0.5 * H * H < np.median(shards.area[core]) < 2.0 * H * H    # chips of the thickness at the impact
    assert np.median(shards.area[chips & (d > 0.75 * radius)]) > 3.0 * np.median(shards.area[core])
    assert np.median(shards.area[d > radius + 0.02]) > 5.0 * np.median(shards.area[chips])
    # the zone's radius and the shard count are the flat pane's for the same glass, pane and impact (7 % and 3 %
    # measured: the patterns differ by their random walks)
    flat = run(Contact(Pane(square(1.0), [], H, LIBRARY.get_preset("annealed_soda_lime")), np.array([0.07, 0.04]),
                       np.array([0.0, 0.0, -10.0]), BALL_MASS, BALL_RADIUS, seed=1), BREAKS)
    assert radius == pytest.approx(flat.pattern.crush_radius, rel=0.15)
    assert len(shards) == pytest.approx(len(flat.shards), rel=0.1)


def test_the_curved_comminution_zone_is_deterministic_and_either_side():
    glass = LIBRARY.get_preset("annealed_soda_lime")
    surface = cylinder_section(R_SIDE, 0.5, 0.4, 0.03)
    _c, a = struck(surface, glass, H, 10.0, 3, xy=(0.05, 0.02))
    _c, b = struck(surface, glass, H, 10.0, 3, xy=(0.05, 0.02))
    assert np.array_equal(a.shards.vertices, b.shards.vertices) and np.array_equal(a.shards.volume, b.shards.volume)
    p, n = nearest(surface, (0.05, 0.02))
    back = run(CurvedContact(CurvedPane(surface, H, glass), p - 0.5 * H * n, 10.0 * n, BALL_MASS, BALL_RADIUS,
                             seed=3), BREAKS)
    assert back.layout.side == -1.0 and back.pattern.crush_radius > 0.0
    assert all_closed(back.shards) and fills(back)


def test_a_globe_has_its_comminution_zone_where_cracks_run_past_the_log_map():
    """The globe's cracks are carried onto its flattening: the zone is laid out there, at the flattening's scale
    round the impact, and is a geodesic disc (on the sphere: distance = R x the angle)."""
    r_globe = 0.15
    contact, result = struck(sphere_globe(r_globe, 0.05, 0.015), LIBRARY.get_preset("annealed_soda_lime"), 0.002,
                             10.0, 1, point=(r_globe, 0.0, 0.0))
    assert result.layout.polar is not None                            # cracks carried past the log map
    radius = result.pattern.crush_radius
    assert radius > 0.0 and result.layout.polar.crush_radius == radius
    c = result.shards.centroid
    p = np.asarray(contact.point)
    angle = np.arccos(np.clip((c @ p) / (np.linalg.norm(c, axis=1) * np.linalg.norm(p)), -1.0, 1.0))
    d = r_globe * angle
    small = result.shards.area < 2.0 * 0.002 ** 2 * 9                # chips: under 3 thicknesses across
    assert np.count_nonzero(small & (d < radius)) > 0.8 * np.count_nonzero(small)
    assert 0.5 <= cumulative_exponent(result.shards.area) <= 1.0
    assert all_closed(result.shards) and fills(result)


# -- chemically strengthened glass ------------------------------------------------------------------------

def cover_glasses():
    """A curved cover glass 0.2 x 0.2 m: a cylinder section (developable) and a doubly curved torus patch."""
    return {"cylinder": cylinder_section(0.3, 0.2, 0.2, 0.01), "doubly curved": windshield(0.6, 0.3, 0.2, 0.2, 0.01)}


def chem_struck(surface, material, speed, seed=1, h=0.001):
    """The flat tests' 16 g steel ball (16 mm across) on 1 mm glass."""
    return struck(surface, material, h, speed, seed, xy=(0.01, 0.0), mass=0.0163, radius=0.008)[1]


@pytest.fixture(scope="module")
def chem_panes():
    glass = LIBRARY.get_preset("aluminosilicate_chem")
    return {(name, speed): chem_struck(surface, glass, speed)
            for name, surface in cover_glasses().items() for speed in (1.0, 3.0, 6.0)}


@pytest.mark.parametrize("name", ["cylinder", "doubly curved"])
@pytest.mark.parametrize("speed", [1.0, 3.0, 6.0])
def test_curved_chemically_strengthened_fragments_are_exponential(chem_panes, name, speed):
    """Dawara & Viswanathan (2026): the cumulative fragment-area distribution is exponential (areas on the glass)."""
    result = chem_panes[name, speed]
    assert not any("radial pattern used" in note or "only roughly" in note for note in result.notes)
    assert len(result.pattern.polylines) == 0                       # fragments, not a radial star
    assert_exponential_areas(result)


@pytest.mark.parametrize("name", ["cylinder", "doubly curved"])
def test_curved_chemically_strengthened_curves_collapse_when_divided_by_their_mean(chem_panes, name):
    means = {s: chem_panes[name, s].shards.area.mean() for s in (1.0, 3.0, 6.0)}
    assert means[1.0] > 1.5 * means[6.0]                             # the impact energy moves the mean
    normalised = {s: chem_panes[name, s].shards.area / means[s] for s in means}
    speeds = sorted(normalised)
    for i, a in enumerate(speeds):
        for b in speeds[i + 1:]:
            na, nb = len(normalised[a]), len(normalised[b])
            assert ks_two(normalised[a], normalised[b]) < 1.63 * math.sqrt((na + nb) / (na * nb)), (name, a, b)


def test_curved_chemically_strengthened_fragments_fill_the_pane_and_are_closed(chem_panes):
    for name in ("cylinder", "doubly curved"):
        result = chem_panes[name, 3.0]
        assert all_closed(result.shards) and fills(result), name
        assert np.all(result.release_time == 0.0) and len(result.release_time) == len(result.shards)


def test_curved_chemically_strengthened_mean_shrinks_as_central_tension_grows_and_is_deterministic():
    chem = LIBRARY.get_preset("aluminosilicate_chem")
    surface = cover_glasses()["cylinder"]
    means, tensions = [], []
    for depth in (2.0e-5, 7.0e-5):
        result = chem_struck(surface, dataclasses.replace(chem, compression_depth=depth), 2.0, seed=4)
        tensions.append(result.parameters.central_tension)
        means.append(result.shards.area.mean())
    assert tensions[0] < tensions[1] and means[0] > means[1], means
    again = chem_struck(surface, dataclasses.replace(chem, compression_depth=7.0e-5), 2.0, seed=4)
    assert np.array_equal(again.shards.vertices, result.shards.vertices)
