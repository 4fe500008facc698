"""Tempered glass dices: the whole pane falls into cells of a hard-core point process. SI units.

The published BREAK method is a Voronoi tessellation over a calibrated Strauss hard-core process
(Pourmoghaddam, Kraus, Schneider & Siebert, Glass Struct. Eng. 2019). Here the process is a jittered
triangular lattice: every point moves at most :data:`JITTER` of the spacing, so no two points come
closer than (1 - 2 JITTER) spacings (the hard core) and the count in a 50 x 50 mm square barely varies,
as in the fragmentation test. Round the impact the lattice gives way to rings of radially long, larger
cells, and along the edges one row of seeds makes strips across the band, longer and larger, as in real
panes.
Everything is vectorised; only the short loop over rings round the impact is sequential.
"""

from __future__ import annotations

import math

import numpy as np
import shapely

from . import laminate
from .faces import merge_slivers
from .pattern import CrackPattern
from .shards import Shards, _ring_table, extrude_rings

#: Fragments in a 50 x 50 mm square count with this area (m^2).
SQUARE_AREA = 0.05 ** 2
#: Pourmoghaddam's model of the fragment count against the stored energy, the table in the appendix of his
#: thesis as Bohmann's fracture-suite holds it (navid_results.py, nfifty_sigm_t: N50 = 5-400 against
#: sigma_m^2 t for t = 1.8-19 mm, E = 70 GPa, nu = 0.23). At every N50 the energy per area U = U_D t of the
#: table grows exactly with t, so the model's N50 depends on the energy density U_D alone, not on the
#: thickness. Fit derived here: U_D = N50_THRESHOLD + N50_SLOPE N50 + N50_CURVATURE N50^2 (J/m^3) gives
#: the table's 27 rows within 0.13 %. The model puts N50 = 40, the EN 12150-1 floor, at sigma_m = 34.4 MPa,
#: sigma_s = 68.7 MPa (ASTM C1048's fully-tempered minimum is 69 MPa), and N50 -> 0 at 5.6 kJ/m^3, where
#: Pourmoghaddam's own counts fall to 3-6 (dicing threshold 6 kJ/m^3, see glass_type).
N50_THRESHOLD = 5605.4
N50_SLOPE = 109.27
N50_CURVATURE = 0.25499
#: The log-log fit N50 = N50_PREFACTOR (U / kJ m^-3)^N50_EXPONENT of Pourmoghaddam's 22 measured points with
#: N50 >= 10 (data digitised in fracture-suite, navid_results.py, nfifty_ud), least squares derived here.
#: Kept for the chemically strengthened heuristic (see chemical), which needs a law without a threshold.
N50_PREFACTOR = 0.72
N50_EXPONENT = 1.63
#: EN 12150-1 reports the square with the fewest fragments, so N50 is the coarsest square's count. A
#: stationary process's square-to-square count varies (the half count of the cells the border cuts):
#: measured here on this lattice, sd = COUNT_SPREAD N50^(1/4) (0.39-0.48 from N50 = 10 to 190); the
#: coarsest of the ~20 squares of a 0.36-0.4 m pane lies about two of those below the mean. The lattice's
#: mean count is set that far above N50 so that its coarsest square counts N50.
COUNT_SPREAD = 0.45
COARSEST_SPREADS = 2.0
#: Speed of the dicing front (m/s): 1,458 m/s in high-speed video (Slow Mo Guys, shown by the Am. Ceram. Soc.);
#: 1.5e3 m/s in tempered disks (J. Soc. Mater. Sci. Japan 40 (1991) 46); Chaudhri (Mater. Sci. Forum 662,
#: 2011) 1,700 +- 100 m/s in Prince Rupert's drops. The middle value.
DICING_FRONT_SPEED = 1.5e3
#: EN 12150-1 leaves out an 80 mm radius round the impact and a 25 mm band along the edges because the
#: fragments there are larger; those are the zones where this model makes them larger.
IMPACT_ZONE = 0.08
EDGE_BAND = 0.025
#: At the impact a cell is IMPACT_AREA_FACTOR times larger and IMPACT_ELONGATION times longer radially
#: than wide (heuristic; long shards near a central impact: Aronen, Glaston 2020). Both fall to 1 at the
#: zone's rim.
IMPACT_AREA_FACTOR = 4.0
IMPACT_ELONGATION = 3.0
#: Along the edges the lattice gives way to one row of seeds a lattice spacing apart, half a spacing inside
#: the band's inner side: the cells there are strips that run from the edge across the band (EN 12150-1
#: allows long strips at the edge; heuristic widths), and the lattice's cells beyond keep their size.
#: Ghost seeds lie this many mean seed spacings outside the pane's bounds.
GHOST_PAD = 25.0
#: Jitter radius as a fraction of the lattice spacing (hard core = 1 - 2 JITTER spacings).
JITTER = 0.3
#: A cell cut by the square's border counts one half, which is its mean share inside along a side but
#: twice its share (a quarter) at each of the four corners: the count of a tessellation with lambda cells
#: per m^2 is lambda A + 4 (1/2 - 1/4) = lambda A + 1 (measured here: +1.2 from N50 = 15 to 230).
CORNER_EXCESS = 1.0


def n50_from_energy(dicing_energy: float) -> float:
    """EN 12150-1 count N50 (coarsest 50 x 50 mm square) from U_D (J/m^3): Pourmoghaddam's model, see N50_THRESHOLD.

    The root of U_D = N50_THRESHOLD + N50_SLOPE N50 + N50_CURVATURE N50^2; 0 below the threshold.
    """
    excess = max(dicing_energy, 0.0) - N50_THRESHOLD
    if excess <= 0.0:
        return 0.0
    b, c = N50_SLOPE, N50_CURVATURE
    return 2.0 * excess / (b + math.sqrt(b * b + 4.0 * c * excess))


def n50_fit(energy: float) -> float:
    """N50 = 0.72 (U / kJ m^-3)^1.63 from an energy density U (J/m^3): the log-log fit of Pourmoghaddam's points."""
    return N50_PREFACTOR * (max(energy, 0.0) / 1.0e3) ** N50_EXPONENT


def mean_count(n50: float) -> float:
    """Mean EN 12150-1 count of a 50 x 50 mm square whose coarsest square counts ``n50`` (see COUNT_SPREAD)."""
    return n50 + COARSEST_SPREADS * COUNT_SPREAD * max(n50, 0.0) ** 0.25


def spacing(n50: float) -> float:
    """Spacing (m) of a triangular lattice whose coarsest 50 x 50 mm square counts ``n50`` (see intensity)."""
    return math.sqrt(2.0 / (math.sqrt(3.0) * intensity(n50)))


def intensity(n50: float) -> float:
    """Cells per m^2 whose coarsest EN 12150-1 square counts ``n50`` (see COUNT_SPREAD and CORNER_EXCESS)."""
    mean = mean_count(n50)
    return max(mean - CORNER_EXCESS, 0.5 * mean) / SQUARE_AREA


def _zone_share() -> float:
    """Cells in the impact zone over cells of the far-field lattice on the same disc: 2 int_0^1 s / f(s) ds."""
    s = (np.arange(2000) + 0.5) / 2000
    return float(2.0 * np.mean(s / (1.0 + (IMPACT_AREA_FACTOR - 1.0) * (1.0 - s) ** 2)))


ZONE_SHARE = _zone_share()


def predicted_fragments(polygon: shapely.Polygon, impact, n50: float, impact_zone: float, edge_band: float) -> float:
    """Expected fragment count: the lattice's over the pane, less what the impact zone and edge band thin out."""
    lam = intensity(n50)
    area = polygon.area
    zone = shapely.intersection(shapely.Point(impact).buffer(impact_zone, 64), polygon).area if impact_zone > 0 else 0.0
    inner = polygon.buffer(-edge_band, join_style="mitre") if edge_band > 0 else polygon
    if inner.is_empty:
        return lam * (area - (1.0 - ZONE_SHARE) * zone)
    a = spacing(n50)
    row = polygon.buffer(-row_depth(a, edge_band), join_style="mitre").boundary.length / a if edge_band > 0 else 0.0
    return lam * (inner.area - (1.0 - ZONE_SHARE) * zone) + row


def _lattice(bounds, a: float, rng: np.random.Generator) -> np.ndarray:
    """A jittered triangular lattice of spacing ``a`` (m), turned and shifted at random, covering ``bounds``."""
    x0, y0, x1, y1 = bounds
    centre = np.array([(x0 + x1) / 2, (y0 + y1) / 2])
    half = 0.5 * math.hypot(x1 - x0, y1 - y0) + a
    row = a * math.sqrt(3.0) / 2
    ni, nj = int(math.ceil(half / a)) + 1, int(math.ceil(half / row)) + 1
    i, j = np.meshgrid(np.arange(-ni, ni + 1), np.arange(-nj, nj + 1))
    shift = rng.uniform(0.0, 1.0, 2)
    u = (i + 0.5 * (j % 2) + shift[0]) * a
    v = (j + shift[1]) * row
    uv = np.stack([u.ravel(), v.ravel()], axis=1)
    theta = rng.uniform(0.0, math.pi / 3)
    c, s = math.cos(theta), math.sin(theta)
    xy = uv @ np.array([[c, s], [-s, c]]) + centre
    box = (np.abs(xy[:, 0] - centre[0]) <= (x1 - x0) / 2 + a) & (np.abs(xy[:, 1] - centre[1]) <= (y1 - y0) / 2 + a)
    xy = xy[box]
    r = JITTER * a * np.sqrt(rng.uniform(0.0, 1.0, len(xy)))
    phi = rng.uniform(0.0, 2 * math.pi, len(xy))
    return xy + np.stack([r * np.cos(phi), r * np.sin(phi)], axis=1)


def _impact_rings(impact: np.ndarray, a: float, zone: float, rng: np.random.Generator) -> np.ndarray:
    """Rings of points round the impact out to ``zone`` m: cells larger and radially longer near the centre."""
    cell = math.sqrt(3.0) / 2 * a * a                   # far-field cell area (m^2)
    points = []
    inner = 0.0
    while inner < zone:
        # one annulus [inner, inner + dr] of cells dr x dt round a ring at its middle; the last ends at the rim
        s = min((inner + 0.5 * math.sqrt(cell)) / zone, 1.0)
        area = cell * (1.0 + (IMPACT_AREA_FACTOR - 1.0) * (1.0 - s) ** 2)
        elong = 1.0 + (IMPACT_ELONGATION - 1.0) * (1.0 - s)
        dr = min(math.sqrt(area * elong), zone - inner)
        if zone - inner - dr < 0.5 * dr:
            dr = zone - inner
        dt = area / dr
        r = inner + 0.5 * dr
        inner += dr
        n = max(3, int(round(2 * math.pi * r / dt)))
        phi = rng.uniform(0.0, 2 * math.pi) + 2 * math.pi * (np.arange(n) + rng.uniform(-JITTER, JITTER, n)) / n
        radius = r + dr * rng.uniform(-JITTER, JITTER, n) * 0.5
        points.append(impact + np.stack([radius * np.cos(phi), radius * np.sin(phi)], axis=1))
    return np.concatenate(points) if points else np.zeros((0, 2))


def seeds(polygon: shapely.Polygon, impact: np.ndarray, n50: float, impact_zone: float, edge_band: float,
          rng: np.random.Generator) -> np.ndarray:
    """The fragment seeds (k, 2) in the pane frame (m), all inside ``polygon``."""
    a = spacing(n50)
    xy = _lattice(polygon.bounds, a, rng)
    if impact_zone > 0:
        d = np.hypot(xy[:, 0] - impact[0], xy[:, 1] - impact[1])
        rim = impact_zone
        xy = np.concatenate([xy[d >= rim], _impact_rings(impact, a, rim, rng)])
    shapely.prepare(polygon)
    xy = xy[shapely.contains_xy(polygon, xy[:, 0], xy[:, 1])]
    if edge_band > 0 and len(xy) and not polygon.buffer(-edge_band, join_style="mitre").is_empty:
        ring = np.hypot(xy[:, 0] - impact[0], xy[:, 1] - impact[1]) < impact_zone
        xy = xy[ring | (boundary_distance(polygon, xy) >= edge_band)]
        strip = _edge_row(polygon, a, edge_band, rng)
        if len(strip):
            strip = strip[np.hypot(strip[:, 0] - impact[0], strip[:, 1] - impact[1]) >= impact_zone]
            strip = strip[shapely.contains_xy(polygon, strip[:, 0], strip[:, 1])]
            xy = np.concatenate([xy, strip])
    return xy


def row_depth(a: float, edge_band: float) -> float:
    """Depth (m) of the edge band's row of seeds, for lattice spacing ``a`` (m) and band ``edge_band`` (m):
    half a spacing inside the band, at least mid-band."""
    return max(0.5 * edge_band, edge_band - 0.5 * a)



def _edge_row(polygon: shapely.Polygon, a: float, edge_band: float, rng: np.random.Generator) -> np.ndarray:
    """Seeds a lattice spacing ``a`` apart along the edge band (outline and holes), jittered."""
    middle = shapely.get_parts(polygon.buffer(-row_depth(a, edge_band), join_style="mitre").boundary)
    points = []
    for line in middle:
        count = max(3, int(round(line.length / a)))
        at = (np.arange(count) + rng.uniform(0.0, 1.0) + rng.uniform(-JITTER, JITTER, count)) * (line.length / count)
        points.append(shapely.get_coordinates(shapely.line_interpolate_point(line, np.mod(at, line.length))))
    if not points:
        return np.zeros((0, 2))
    xy = np.concatenate(points)
    r = JITTER * a * np.sqrt(rng.uniform(0.0, 1.0, len(xy)))
    phi = rng.uniform(0.0, 2 * math.pi, len(xy))
    return xy + np.stack([r * np.cos(phi), r * np.sin(phi)], axis=1)


def boundary_distance(polygon: shapely.Polygon, xy: np.ndarray) -> np.ndarray:
    """Distance (m) from each point ``xy`` (k, 2) to the pane's outline or a hole's edge."""
    rings = [np.asarray(polygon.exterior.coords)] + [np.asarray(r.coords) for r in polygon.interiors]
    segments = np.concatenate([np.stack([r[:-1], r[1:]], axis=1) for r in rings])
    if len(segments) > 64:
        return shapely.distance(polygon.boundary, shapely.points(xy))
    best = np.full(len(xy), np.inf)
    for a, b in segments:                          # few edges: one vectorised pass per edge
        d = b - a
        t = np.clip(((xy - a) @ d) / max(float(d @ d), 1e-300), 0.0, 1.0)
        near = xy - (a + t[:, None] * d)
        np.minimum(best, np.einsum("ij,ij->i", near, near), out=best)
    return np.sqrt(best)


def tessellate(polygon: shapely.Polygon, points: np.ndarray, min_area: float, depth: np.ndarray | None = None):
    """Voronoi cells of ``points`` clipped to ``polygon`` (holes too), as packed rings for extrusion.

    The cells come from the Delaunay triangulation (Qhull): each cell's vertices are the circumcentres of
    the triangles round its seed, in angle order (counter-clockwise). A ring of ghost seeds outside the
    pane bounds every cell. A cell whose farthest vertex is nearer its seed than the pane's boundary is
    wholly inside and stays packed; only the others become shapely polygons, are clipped, and their
    slivers under ``min_area`` m^2 merge. ``depth`` (k,) m, if given, is a lower bound of each point's
    distance from the polygon's boundary (default: measured). Returns (xy, ring_of, ring_shard, convex,
    maybe_edge), see :func:`shards.extrude_rings`.
    """
    from scipy.spatial import Delaunay
    if len(points) < 3:
        faces = shapely.orient_polygons(np.array([polygon], dtype=object), exterior_cw=False)
        xy, ring_of, ring_shard = _ring_table(faces)
        return xy, ring_of, ring_shard, np.zeros(1, bool), np.ones(len(xy), bool)
    n = len(points)
    x0, y0, x1, y1 = polygon.bounds
    # Ghosts far enough out that no point of the pane is nearer a ghost than a seed: seeds are never more
    # than a few mean spacings apart (impact zone and edge band included), the ghosts are GHOST_PAD away.
    step = math.sqrt(polygon.area / n)
    pad = GHOST_PAD * step + 1e-3 * max(x1 - x0, y1 - y0)
    gx = np.linspace(x0 - pad, x1 + pad, max(2, int(math.ceil((x1 - x0 + 2 * pad) / (4 * step))) + 1))
    gy = np.linspace(y0 - pad, y1 + pad, max(2, int(math.ceil((y1 - y0 + 2 * pad) / (4 * step))) + 1))[1:-1]
    ghosts = np.concatenate([np.stack([gx, np.full_like(gx, y0 - pad)], 1),
                             np.stack([gx, np.full_like(gx, y1 + pad)], 1),
                             np.stack([np.full_like(gy, x0 - pad), gy], 1),
                             np.stack([np.full_like(gy, x1 + pad), gy], 1)])
    seeds_all = np.concatenate([points, ghosts])
    tri = Delaunay(seeds_all).simplices
    centre = _circumcentres(seeds_all[tri])
    seed = tri.ravel()
    which = np.repeat(np.arange(len(tri)), 3)
    real = seed < n
    seed, which = seed[real], which[real]
    rel = centre[which] - points[seed]
    order = np.argsort(seed + (np.arctan2(rel[:, 1], rel[:, 0]) + math.pi) / (2 * math.pi + 1e-6))
    seed, which, rel = seed[order], which[order], rel[order]
    ring_xy = centre[which]
    count = np.bincount(seed, minlength=n)
    start = np.r_[0, np.cumsum(count)[:-1]]
    radius = np.maximum.reduceat(np.hypot(rel[:, 0], rel[:, 1]), start)
    depth = boundary_distance(polygon, points) if depth is None else depth
    inside = depth > radius * (1.0 + 1e-9) + 1e-12
    # wholly inside: packed as they are
    keep_vertex = inside[seed]
    xy_in = ring_xy[keep_vertex]
    new_index = np.cumsum(inside) - 1
    ring_in = new_index[seed[keep_vertex]]
    n_in = int(inside.sum())
    # cut by the boundary: shapely polygons, clipped, slivers merged
    cut_seed = np.nonzero(~inside)[0]
    cut_vertex = ~keep_vertex
    cut_ring = np.searchsorted(cut_seed, seed[cut_vertex])
    cells = shapely.polygons(shapely.linearrings(ring_xy[cut_vertex], indices=cut_ring))
    cut = polygon_parts(shapely.intersection(cells, polygon))
    cut = shapely.orient_polygons(merge_slivers(cut, min_area), exterior_cw=False)
    xy_cut, ring_cut, shard_cut = _ring_table(cut)
    xy = np.concatenate([xy_in, xy_cut])
    ring_of = np.concatenate([ring_in, ring_cut + n_in])
    ring_shard = np.concatenate([np.arange(n_in), shard_cut + n_in])
    convex = np.r_[np.ones(n_in, bool), np.zeros(len(cut), bool)]
    maybe_edge = np.r_[np.zeros(len(xy_in), bool), np.ones(len(xy_cut), bool)]
    return xy, ring_of, ring_shard, convex, maybe_edge


def _circumcentres(corners: np.ndarray) -> np.ndarray:
    """Circumcentres (T, 2) of triangles ``corners`` (T, 3, 2), computed relative to the first corner."""
    a = corners[:, 0]
    b = corners[:, 1] - a
    c = corners[:, 2] - a
    d = 2.0 * (b[:, 0] * c[:, 1] - b[:, 1] * c[:, 0])
    b2 = (b * b).sum(1)
    c2 = (c * c).sum(1)
    ux = (c[:, 1] * b2 - b[:, 1] * c2) / d
    uy = (b[:, 0] * c2 - c[:, 0] * b2) / d
    return a + np.stack([ux, uy], axis=1)


def polygon_parts(geometries: np.ndarray) -> np.ndarray:
    """The polygons of ``geometries`` with area, collections and multi-polygons opened (two levels)."""
    parts = shapely.get_parts(shapely.get_parts(geometries))
    return parts[(shapely.get_type_id(parts) == 3) & (shapely.area(parts) > 0.0)]


def release_times(centroids: np.ndarray, impact: np.ndarray, front_speed: float) -> np.ndarray:
    """When the dicing front reaches each shard (s): its distance from the impact over the front speed."""
    return np.hypot(centroids[:, 0] - impact[0], centroids[:, 1] - impact[1]) / front_speed


def dice_ply(ply: "laminate.Ply") -> tuple[CrackPattern, Shards]:
    """A tempered ply of a laminate dices on its own seeds (its own stream of the contact's seed)."""
    values = ply.values
    rng = np.random.default_rng(np.random.SeedSequence(laminate.ply_seed(ply.seed, ply.index)).spawn(4)[3])
    points = seeds(ply.polygon, ply.impact, values["n50"], values["dicing_impact_zone"], values["dicing_edge_band"],
                   rng)
    xy, ring_of, ring_shard, convex, maybe_edge = tessellate(ply.polygon, points, ply.min_area)
    shards = extrude_rings(xy, ring_of, ring_shard, ply.polygon, ply.thickness, ply.density, convex, maybe_edge)
    return CrackPattern([], np.zeros(0, np.uint8), np.asarray(ply.impact, float), headings=np.zeros(0)), shards


laminate.PLY_FRACTURES["tempered"] = dice_ply
