"""Each glass type breaks its own way, checked against published data (issue 6).

Tempered counts follow EN 12150-1 (50 x 50 mm squares, cut fragments count one half, 25 mm edge band and
80 mm round the impact left out) and Pourmoghaddam's N50 data (digitised in Bohmann's fracture-suite).
"""

import dataclasses
import math

import numpy as np
import pytest
import shapely
import trimesh

from glass_fracture_node.core import FractureError, Pane, dicing, en12150, run
from glass_fracture_node.core.glass_type import GlassType, classify
from glass_fracture_node.core.model import Contact
from glass_fracture_node.core.pipeline import predicted_shards

from conftest import make_contact, square

#: Slow impacts below the breaking threshold leave the pane whole (core/threshold.py); these tests measure
#: how a pane breaks, so they set the threshold aside where the impact is slow.
BREAKS = {"breaking_speed": 0.0}
#: Pourmoghaddam's N50 against U_D (kJ/m^3), the table of issue 6; its "12-14 kJ/m^3: 42-51" is the mean
#: of the five digitised points it summarises (11.7-13.8 kJ/m^3, N50 42.0-50.5).
N50_DATA = [(8.1, 20.0), (12.65, 45.2), (18.5, 95.0), (29.0, 160.0), (34.5, 188.0)]
#: Just above the dicing threshold (6 kJ/m^3) the data spread from 4-6 fragments (8 mm, 7.0-7.6 kJ/m^3)
#: to 10-12 (12 mm, 6.3-6.5 kJ/m^3).
N50_LOW = (6.4, (4.0, 12.0))
#: Pourmoghaddam's model, rows of the appendix table (fracture-suite navid_results.py, nfifty_sigm_t):
#: (N50, sigma_m^2 t / 1000 in MPa^2 mm for t = 4 mm); U_D = 4 (1 - nu) sigma_m^2 / (5 E), E = 70 GPa, nu = 0.23.
POURMOGHADDAM_MODEL = [(5, 2.80), (20, 3.59), (40, 4.72), (100, 8.67), (200, 17.12), (400, 40.96)]


def compression_for(material, u_d):
    """Surface compression (Pa) that stores ``u_d`` J/m^3: sigma_s = sqrt(5 E U_D / (1 - nu))."""
    return math.sqrt(5.0 * material.youngs_modulus * u_d / (1.0 - material.poisson_ratio))


def tempered(materials, sigma_s=None, u_d=None):
    base = materials["fully_tempered"]
    if u_d is not None:
        sigma_s = compression_for(base, u_d)
    return dataclasses.replace(base, name="tempered_test", surface_compression=sigma_s)


def diced(material, size=0.4, thickness=0.006, point=(0.05, 0.02), seed=1, holes=(), speed=10.0):
    pane = Pane(square(size), list(holes), thickness, material, framed=True)
    contact = Contact(pane, np.array(point, float), np.array([0.0, 0.0, -speed]), 0.145, 0.0366, seed=seed)
    return contact, run(contact, BREAKS)


# -- glass type from the material ---------------------------------------------------------------------
@pytest.mark.parametrize("preset,kind", [
    ("annealed_soda_lime", GlassType.ANNEALED), ("borosilicate", GlassType.ANNEALED),
    ("fused_silica", GlassType.ANNEALED), ("lead_crystal", GlassType.ANNEALED),
    ("heat_strengthened", GlassType.HEAT_STRENGTHENED), ("fully_tempered", GlassType.TEMPERED),
    ("aluminosilicate_chem", GlassType.CHEMICALLY_STRENGTHENED), ("pmma", GlassType.POLYMER_BRITTLE),
    ("polycarbonate", GlassType.POLYMER_DUCTILE)])
def test_presets_have_their_glass_type(materials, preset, kind):
    assert classify(materials[preset], 0.006) == kind


@pytest.mark.parametrize("sigma_s,kind", [(0.0, GlassType.ANNEALED), (20e6, GlassType.ANNEALED),
                                          (24e6, GlassType.HEAT_STRENGTHENED), (50e6, GlassType.HEAT_STRENGTHENED),
                                          (53e6, GlassType.TEMPERED), (69e6, GlassType.TEMPERED),
                                          (150e6, GlassType.TEMPERED)])
def test_custom_surface_compression_picks_the_type(materials, sigma_s, kind):
    """ASTM C1048 bands: heat-strengthened 24-52 MPa; dicing from U_D = 6 kJ/m^3 (52 MPa in soda-lime)."""
    material = dataclasses.replace(materials["annealed_soda_lime"], surface_compression=sigma_s)
    assert classify(material, 0.006) == kind


def test_a_deep_compressive_layer_is_thermal_a_shallow_one_ion_exchanged(materials):
    chem = materials["aluminosilicate_chem"]
    assert classify(chem, 0.001) == GlassType.CHEMICALLY_STRENGTHENED
    # the same layer in a pane so thin that it reaches past a tenth of the thickness reads as thermal
    assert classify(chem, 0.0003) == GlassType.TEMPERED


def test_the_wire_reports_the_glass_type(materials):
    result = run(make_contact(materials, material="heat_strengthened"))
    assert result.parameters.glass_type == GlassType.HEAT_STRENGTHENED
    assert result.parameters.dicing_energy == pytest.approx(0.78 * 4e7 ** 2 / (5 * 7e10))
    assert result.parameters.central_tension == pytest.approx(2e7)


# -- tempered glass dices ------------------------------------------------------------------------------
@pytest.fixture(scope="module")
def n50_runs(materials):
    """EN 12150-1 counts on a 0.4 m pane for U_D across Pourmoghaddam's range."""
    out = {}
    for u_d, _ in [N50_LOW] + N50_DATA:
        contact, result = diced(tempered(materials, u_d=u_d * 1e3))
        out[u_d] = (contact, result, en12150.count(result.shards.polygons, contact.pane.polygon(), contact.point))
    return out


@pytest.mark.parametrize("n50,sigma_m2_t", POURMOGHADDAM_MODEL)
def test_n50_law_is_pourmoghaddams_model(n50, sigma_m2_t):
    sigma_m2 = sigma_m2_t * 1e3 / 4.0 * 1e12                          # Pa^2, at t = 4 mm
    u_d = 4.0 * (1.0 - 0.23) * sigma_m2 / (5.0 * 70e9)
    assert dicing.n50_from_energy(u_d) == pytest.approx(n50, rel=0.01, abs=0.1)


@pytest.mark.parametrize("u_d,n50", N50_DATA)
def test_typical_square_matches_pourmoghaddam(n50_runs, u_d, n50):
    _, result, counts = n50_runs[u_d]
    assert len(counts.counts) >= 20
    assert abs(counts.median - n50) <= 0.35 * n50, (u_d, counts.median, n50)
    model = result.parameters["n50"]
    assert model == pytest.approx(dicing.n50_from_energy(u_d * 1e3))
    # N50 is the coarsest square's count (EN 12150-1); the typical square lies the count's spread above it
    assert abs(counts.median - dicing.mean_count(model)) <= 0.03 * model + 0.5
    assert abs(counts.minimum - model) <= 0.05 * model + 1.0


def test_just_above_the_dicing_threshold_it_dices(n50_runs):
    u_d, (low, high) = N50_LOW
    _, result, counts = n50_runs[u_d]
    assert result.parameters.glass_type == GlassType.TEMPERED
    assert low <= counts.minimum and counts.median <= high


def test_n50_rises_with_stored_energy(n50_runs):
    medians = [n50_runs[u][2].median for u in sorted(n50_runs)]
    assert all(b > a for a, b in zip(medians, medians[1:])), medians


#: Pourmoghaddam's model puts N50 = 40 at sigma_s = 68.7 MPa; ASTM C1048's fully tempered glass starts at
#: 69 MPa, and from there EN 12150-1's floor holds: 40 for 4-12 mm, 15 for 3 mm (Lee et al. 2012).
EN_FLOOR_FROM = 69e6


@pytest.mark.parametrize("thickness,floor,seed", [(0.004, 40, 3), (0.008, 40, 4), (0.012, 40, 5), (0.003, 15, 6)])
def test_coarsest_square_meets_en12150_floor(materials, thickness, floor, seed):
    contact, result = diced(tempered(materials, sigma_s=EN_FLOOR_FROM), size=0.36, thickness=thickness, seed=seed)
    counts = en12150.count(result.shards.polygons, contact.pane.polygon(), contact.point)
    assert result.parameters["n50"] >= 40.0
    assert counts.minimum >= floor, (thickness, counts.minimum)


def test_whole_pane_dices_and_tiles_it(materials):
    holes = [np.array([[0.05, 0.05], [0.12, 0.05], [0.12, 0.12], [0.05, 0.12]])]
    contact, result = diced(tempered(materials, 1.0e8), size=0.3, holes=holes)
    polygon = contact.pane.polygon()
    shards = result.shards
    h = contact.pane.thickness
    assert abs(len(shards) - predicted_shards(result.parameters, polygon, contact.point)) <= 0.05 * len(shards)
    assert abs(shards.area.sum() - polygon.area) <= 1e-9 * polygon.area
    assert abs(shards.volume.sum() - polygon.area * h) <= 1e-9 * polygon.area * h
    polys = shards.polygons
    tree = shapely.STRtree(polys)
    a, b = tree.query(polys, predicate="overlaps")
    keep = a < b
    overlap = shapely.area(shapely.intersection(polys[a[keep]], polys[b[keep]])).sum() if keep.any() else 0.0
    assert overlap <= 1e-12
    assert shapely.union_all(polys).area == pytest.approx(polygon.area, rel=1e-9)
    assert not shapely.intersects(shapely.union_all(polys), shapely.Point(0.085, 0.085))    # the hole stays empty
    for i in range(0, len(shards), 7):
        mesh = trimesh.Trimesh(*shards.mesh(i), process=False)
        assert mesh.is_watertight and mesh.is_winding_consistent and mesh.volume > 0, i
        assert mesh.volume == pytest.approx(shards.volume[i], rel=1e-6)


def test_dicing_is_deterministic(materials):
    _, one = diced(tempered(materials, 1.0e8), size=0.2, seed=5)
    _, two = diced(tempered(materials, 1.0e8), size=0.2, seed=5)
    _, other = diced(tempered(materials, 1.0e8), size=0.2, seed=6)
    assert np.array_equal(one.shards.vertices, two.shards.vertices)
    assert not np.array_equal(one.shards.area, other.shards.area)


def test_fragments_are_larger_and_radially_long_near_the_impact_and_larger_along_the_edges(n50_runs):
    contact, result, _ = n50_runs[12.65]
    shards = result.shards
    impact = contact.point
    d = np.hypot(*(shards.centroid[:, :2] - impact).T)
    edge = shapely.distance(contact.pane.polygon().boundary, shapely.points(shards.centroid[:, :2]))
    far = (d > 0.12) & (edge > 0.04)
    near = d < 0.05
    band = (edge < 0.012) & (d > 0.12)
    assert shards.area[near].mean() > 1.5 * shards.area[far].mean()
    assert shards.area[band].mean() > 1.2 * shards.area[far].mean()
    # radially long: the in-plane inertia is smallest about the radial direction near the impact
    radial = (shards.centroid[:, :2] - impact) / np.maximum(d, 1e-12)[:, None]
    i2 = shards.inertia[:, :2, :2]
    about_radial = np.einsum("ni,nij,nj->n", radial, i2, radial)
    tangential = np.stack([-radial[:, 1], radial[:, 0]], axis=1)
    about_tangential = np.einsum("ni,nij,nj->n", tangential, i2, tangential)
    ring = (d > 0.015) & (d < 0.06)
    assert np.median(about_tangential[ring] / about_radial[ring]) > 1.5
    assert 0.7 < np.median(about_tangential[far] / about_radial[far]) < 1.4
    # along the edges: strips across the band, long in the direction of the edge's normal
    centres = shapely.points(shards.centroid[:, :2])
    nearest = shapely.get_coordinates(shapely.shortest_line(contact.pane.polygon().boundary, centres)
                                      ).reshape(-1, 2, 2)[:, 0]
    normal = shards.centroid[:, :2] - nearest
    normal /= np.maximum(np.linalg.norm(normal, axis=1), 1e-12)[:, None]
    along = np.stack([-normal[:, 1], normal[:, 0]], axis=1)
    about_normal = np.einsum("ni,nij,nj->n", normal, i2, normal)
    about_along = np.einsum("ni,nij,nj->n", along, i2, along)
    strips = band & (np.abs(shards.centroid[:, 0]) < 0.15) | band & (np.abs(shards.centroid[:, 1]) < 0.15)
    assert np.median(about_along[strips] / about_normal[strips]) > 3.0


def test_release_time_is_distance_over_the_front_speed(n50_runs, materials):
    contact, result, _ = n50_runs[18.5]
    d = np.hypot(*(result.shards.centroid[:, :2] - contact.point).T)
    assert result.parameters["dicing_front_speed"] == 1.5e3
    assert np.allclose(result.release_time, d / 1.5e3)
    assert result.release_time.max() < 0.4 / 1.5e3 and result.release_time.min() >= 0
    annealed = run(make_contact(materials))
    assert np.all(annealed.release_time == 0) and len(annealed.release_time) == len(annealed.shards)


def test_dicing_values_are_overridable(materials):
    material = tempered(materials, 1.0e8)
    pane = Pane(square(0.2), [], 0.006, material)
    contact = Contact(pane, np.array([0.0, 0.0]), np.array([0.0, 0.0, -5.0]), 0.1, 0.02, seed=2)
    result = run(contact, {"n50": 20.0, "dicing_front_speed": 1000.0})
    assert result.parameters.origins["n50"] == 2 and result.parameters["n50"] == 20.0
    expected = predicted_shards(result.parameters, pane.polygon(), contact.point)
    assert expected < 0.04 * (20 - 1) / 0.0025       # the lattice less the impact zone and the edge band
    assert abs(len(result.shards) - expected) <= 0.05 * expected
    assert result.release_time.max() == pytest.approx(np.hypot(*(result.shards.centroid[:, :2]).T).max() / 1000.0)
    with pytest.raises(FractureError, match="max_shards"):
        run(contact, {"n50": 2000.0, "max_shards": 10000})


def test_non_dicing_types_report_nan_for_dicing_values(materials):
    params = run(make_contact(materials)).parameters
    assert math.isnan(params["n50"]) and math.isnan(params["fragment_area"])
    assert params["max_shards"] == 200_000


# -- heat-strengthened glass -----------------------------------------------------------------------------
@pytest.mark.parametrize("speed,seed", [(3.0, 1), (10.0, 2), (30.0, 3)])
def test_heat_strengthened_does_not_dice(materials, speed, seed):
    material = dataclasses.replace(materials["heat_strengthened"], surface_compression=5.0e7)
    contact = make_contact(materials, speed=speed, seed=seed)
    contact.pane.material = material
    result = run(contact, BREAKS)
    assert result.parameters.glass_type == GlassType.HEAT_STRENGTHENED
    counts = en12150.count(result.shards.polygons, contact.pane.polygon(), contact.point)
    assert counts.counts.max() <= 6, counts.counts.max()
    # large pieces that run from the impact to the edges: no concentric cracks; 80 % of the pane lies in
    # pieces that touch the outline, half in pieces that also come within a quarter of the reach of the
    # impact (annealed glass at the same impacts: 15-37 % and 0 %)
    assert result.pattern.count(2) == 0
    polys = result.shards.polygons
    area = contact.pane.polygon().area
    touches_edge = shapely.intersects(polys, contact.pane.polygon().exterior.buffer(1e-6))
    near_impact = shapely.distance(polys, shapely.Point(contact.point)) < 0.25 * result.parameters.reach
    assert result.shards.area[touches_edge].sum() > 0.8 * area
    assert result.shards.area[touches_edge & near_impact].sum() > 0.5 * area


# -- chemically strengthened glass ----------------------------------------------------------------------
def chem_run(material, speed, thickness=0.001, seed=1):
    """A 0.2 m cover-glass pane hit by a 16 g steel ball (16 mm across) at ``speed`` m/s."""
    pane = Pane(square(0.2), [], thickness, material)
    contact = Contact(pane, np.array([0.01, 0.0]), np.array([0.0, 0.0, -speed]), 0.0163, 0.008, seed=seed)
    return run(contact, BREAKS)


def ks_exponential(x):
    """Kolmogorov-Smirnov distance of samples ``x`` (normalised to mean 1) from the unit exponential."""
    xs = np.sort(x)
    f = np.arange(1, len(xs) + 1) / len(xs)
    cdf = 1.0 - np.exp(-xs)
    return max(np.max(np.abs(f - cdf)), np.max(np.abs(f - 1.0 / len(xs) - cdf)))


def ks_two(a, b):
    grid = np.sort(np.concatenate([a, b]))
    fa = np.searchsorted(np.sort(a), grid, side="right") / len(a)
    fb = np.searchsorted(np.sort(b), grid, side="right") / len(b)
    return np.max(np.abs(fa - fb))


@pytest.fixture(scope="module")
def chem_runs(materials):
    return {speed: chem_run(materials["aluminosilicate_chem"], speed) for speed in (1.0, 3.0, 6.0)}


@pytest.mark.parametrize("speed", [1.0, 3.0, 6.0])
def test_chemically_strengthened_fragments_are_exponential(chem_runs, speed):
    """Dawara & Viswanathan (2026): the cumulative fragment-area distribution is exponential."""
    assert_exponential_areas(chem_runs[speed])


def assert_exponential_areas(result):
    """A chemically strengthened result's fragment areas: exponential, of the mean its parameters give."""
    assert result.parameters.glass_type == GlassType.CHEMICALLY_STRENGTHENED
    area = result.shards.area
    x = area / area.mean()
    assert len(x) > 500
    assert ks_exponential(x) < 1.63 / math.sqrt(len(x))            # KS test at the 1 % level
    assert 0.85 < x.std() < 1.15                                    # an exponential's CV is 1
    assert area.mean() == pytest.approx(result.parameters["fragment_area"], rel=0.15)


def test_chemically_strengthened_curves_collapse_when_divided_by_their_mean(chem_runs):
    means = {s: r.shards.area.mean() for s, r in chem_runs.items()}
    assert means[1.0] > 1.5 * means[6.0]                           # the impact energy moves the mean
    normalised = {s: r.shards.area / means[s] for s, r in chem_runs.items()}
    speeds = sorted(normalised)
    for i, a in enumerate(speeds):
        for b in speeds[i + 1:]:
            na, nb = len(normalised[a]), len(normalised[b])
            assert ks_two(normalised[a], normalised[b]) < 1.63 * math.sqrt((na + nb) / (na * nb)), (a, b)


def test_chemically_strengthened_mean_shrinks_as_central_tension_grows(materials):
    chem = materials["aluminosilicate_chem"]
    means, tensions = [], []
    for depth in (2.0e-5, 4.0e-5, 7.0e-5):
        result = chem_run(dataclasses.replace(chem, compression_depth=depth), 2.0, seed=4)
        tensions.append(result.parameters.central_tension)
        means.append(result.shards.area.mean())
    assert tensions == sorted(tensions)
    assert means[0] > means[1] > means[2], means


def test_chemically_strengthened_tiles_the_pane(chem_runs):
    result = chem_runs[3.0]
    area = 0.2 * 0.2
    assert abs(result.shards.area.sum() - area) <= 1e-9 * area
    for i in range(0, len(result.shards), 25):
        mesh = trimesh.Trimesh(*result.shards.mesh(i), process=False)
        assert mesh.is_watertight and mesh.is_winding_consistent and mesh.volume > 0, i


# -- polymers ----------------------------------------------------------------------------------------------
#: Vandenberghe et al. (PRL 110, 174302, 2013): 1 mm PMMA struck by a 4 mm steel ball averaged 4 radial
#: cracks at 19.4 m/s and 8 at 77.8 m/s.
STEEL_BALL_MASS = 7850.0 * 4.0 / 3.0 * math.pi * 0.002 ** 3


@pytest.mark.parametrize("speed,radials", [(19.4, 4), (77.8, 8)])
def test_pmma_keeps_the_radial_law(materials, speed, radials):
    pane = Pane(square(0.1), [], 0.001, materials["pmma"])
    contact = Contact(pane, np.array([0.0, 0.0]), np.array([0.0, 0.0, -speed]), STEEL_BALL_MASS, 0.002, seed=1)
    result = run(contact, BREAKS)
    assert result.parameters.glass_type == GlassType.POLYMER_BRITTLE
    law = 1.7 * math.sqrt(result.parameters.speed_hat)
    assert law == pytest.approx(radials, rel=0.1)                   # 4.2 and 8.5 with the preset's values
    assert abs(result.parameters["radials"] - radials) <= 1
    assert result.pattern.count(0) == result.parameters["radials"]
    assert len(result.shards) > radials


def test_polycarbonate_stays_whole_and_says_why(materials):
    slow = run(make_contact(materials, material="polycarbonate", speed=30.0))
    assert slow.parameters.glass_type == GlassType.POLYMER_DUCTILE
    assert len(slow.shards) == 0 and "below breaking_speed" in slow.reason          # the threshold's answer
    fast = run(make_contact(materials, material="polycarbonate", speed=30.0), BREAKS)
    assert len(fast.shards) == 0 and len(fast.release_time) == 0
    assert "ductile polymer" in fast.reason and "elongation at break 1.2" in fast.reason
    assert predicted_shards(fast.parameters) == 0


# -- annealed glass ------------------------------------------------------------------------------------------
def small_decade(areas):
    """The small-fragment decade (m^2): from the 5th-percentile area A5 up to 10 A5.

    Not the smallest area itself: the smallest few per cent are slivers where cracks meet and where the
    comminution zone's rim cuts the crack pattern, their size set by ``min_shard_area`` (1 mm^2, below which
    slivers merge) and the geometry, not by the fragmentation. A5 lies above that noise and at the small end
    of the fragments, where the power law of broken plates lies (Astrom et al., PRL 92, 245506, 2004).
    """
    low = float(np.percentile(areas, 5))
    return low, 10.0 * low


def cumulative_exponent(areas, window=None):
    """beta of N(>A) ~ A^-beta, least squares in log-log over ``window`` (m^2; default the small decade)."""
    a = np.sort(areas)
    low, high = small_decade(a) if window is None else window
    inside = (a >= low) & (a <= high)
    larger = len(a) - np.searchsorted(a, a[inside], side="left")
    return -np.polyfit(np.log(a[inside]), np.log(larger), 1)[0]


@pytest.fixture(scope="module")
def annealed_runs(materials):
    return {(speed, seed): run(make_contact(materials, speed=speed, seed=seed), BREAKS)
            for speed in (3.0, 10.0, 30.0) for seed in (1, 2)}


@pytest.mark.parametrize("speed", [3.0, 10.0, 30.0])
def test_annealed_fragment_sizes_follow_the_published_power_law(annealed_runs, speed):
    """Cumulative exponent 0.5-1.0 over the small decade (Katsuragi, Sugino & Honjo, PRE 70, 065103, 2004;
    Linna, Astrom & Timonen, PRE 71, 015601, 2005)."""
    for seed in (1, 2):
        areas = annealed_runs[speed, seed].shards.area
        beta = cumulative_exponent(areas)
        assert 0.5 <= beta <= 1.0, (speed, seed, beta)
        # the decade starting at the plate thickness squared (chips below it are 3-D) agrees
        h2 = 0.006 ** 2
        assert 0.5 <= cumulative_exponent(areas, (h2, 10 * h2)) <= 1.0


def test_the_comminution_zone_is_fine_near_the_impact_and_tiles_the_pane(annealed_runs, materials):
    result = annealed_runs[10.0, 1]
    contact = make_contact(materials, speed=10.0, seed=1)
    shards, params = result.shards, result.parameters
    radius = result.pattern.crush_radius
    assert params["crush_share"] == 2.5 and params["crush_fragment"] == 0.006
    assert params.origins["crush_share"] == params.origins["crush_fragment"] == 1          # DEFAULT
    d = np.hypot(*(shards.centroid[:, :2] - contact.point).T)
    chips = d < radius - 0.02
    outside = d > radius + 0.02
    # the zone holds crush_share chips per piece outside it (its radius is set by that count)
    zone, beyond = np.count_nonzero(d < radius), np.count_nonzero(d >= radius)
    assert abs(zone - 2.5 * beyond) <= 0.25 * zone
    # chips grow from the thickness at the impact to 3 thicknesses at the rim; pieces outside are larger
    core = d < 0.25 * radius
    assert 0.5 * 0.006 ** 2 < np.median(shards.area[core]) < 2.0 * 0.006 ** 2
    assert np.median(shards.area[chips & (d > 0.75 * radius)]) > 3.0 * np.median(shards.area[core])
    assert np.median(shards.area[outside]) > 5.0 * np.median(shards.area[chips])
    polygon = contact.pane.polygon()
    assert abs(shards.area.sum() - polygon.area) <= 1e-9 * polygon.area
    assert shapely.union_all(shards.polygons).area == pytest.approx(polygon.area, rel=1e-9)
    for i in np.nonzero(chips)[0][::40]:
        mesh = trimesh.Trimesh(*shards.mesh(i), process=False)
        assert mesh.is_watertight and mesh.is_winding_consistent and mesh.volume > 0, i
    assert len(shards) <= predicted_shards(params)


def test_no_comminution_zone_without_share_or_for_other_glass_types(materials):
    plain = run(make_contact(materials, speed=10.0, seed=1), {**BREAKS, "crush_share": 0.0})
    assert plain.pattern.crush_radius == 0.0 and len(plain.shards) < 320
    assert plain.parameters.origins["crush_share"] == 2                                    # OVERRIDE
    contact = make_contact(materials, speed=10.0, seed=1, material="heat_strengthened")
    hs = run(contact, BREAKS)
    assert hs.parameters["crush_share"] == 0.0 and math.isnan(hs.parameters["crush_fragment"])
    assert hs.pattern.crush_radius == 0.0


@pytest.mark.parametrize("outline,where,n50", [("l_shape", "corner", float("nan")), ("holed", "edge", 30.0),
                                              ("triangle", "corner", 30.0)])
def test_dicing_tiles_any_outline_struck_anywhere(materials, outline, where, n50):
    """An impact on a corner or an edge leaves sparse seeds there; every bit of the pane still gets a shard."""
    from conftest import OUTLINES
    ring = OUTLINES[outline][0]
    point = ring[0] if where == "corner" else 0.5 * (ring[0] + ring[1])
    contact = make_contact(materials, outline=outline, material="fully_tempered", thickness=0.004, point=point)
    result = run(contact, {"n50": n50})
    polygon = contact.pane.polygon()
    assert abs(result.shards.area.sum() - polygon.area) <= 1e-9 * polygon.area
    assert shapely.union_all(result.shards.polygons).area == pytest.approx(polygon.area, rel=1e-9)
    assert result.shards.area.min() >= 1e-6 * 0.999
