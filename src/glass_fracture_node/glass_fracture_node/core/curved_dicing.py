"""Tempered glass on a curved pane dices over the whole surface: seeds by surface area, cells on the surface. SI units.

The same laws as a flat pane (:mod:`.dicing`), laid out in the surface's own geometry:

* **Density.** Far from the impact and the rim the seeds are a hard-core point process with the flat pane's
  intensity per square metre of *surface* (:func:`.dicing.intensity` of the pane's N50): random sequential
  adsorption (Matern's type III hard-core process) of area-uniform candidates on the mesh, with a hard core
  of :data:`HARD_CORE` lattice spacings measured in 3-D (a chord of a few millimetres is its geodesic to
  within (d/R)^2 / 24), stopped when the count is the intensity times the area. Random sequential
  adsorption stopped early is homogeneous: the seeds accepted before any time form the process at that time.
* **Impact zone.** The flat pane's rings of larger, radially longer cells (:func:`.dicing.seeds` on a disc
  of the impact zone's radius) are drawn in the impact's geodesic polar chart (:mod:`.chart`): their radii
  are geodesic distances and their directions the angles at the impact.
* **Edge band.** Seeds within the edge band of the rim (3-D distance to the rim polyline, the geodesic one
  to the same order) give way to one row of seeds a lattice spacing apart along the iso-line of that
  distance at the flat pane's row depth, as :mod:`.dicing` does along the inner offset of a flat outline.
* **Cells.** Voronoi cells of the seeds in the conformal flattening of the whole pane (:mod:`.flatten`),
  clipped to its outline (:func:`.dicing.tessellate`). A conformal map is a similarity to first order at
  every point, so each cell is the surface's Voronoi cell to first order in (cell size x the gradient of the
  log of the map's scale); on a developable pane (a cylinder section) it is exact. A bottle's flattening is
  cut open along a seam on its far side: the seeds near it are seen from its other side too (ghosts,
  :func:`across_seam`), so the cells the seam crosses are cut where the surface's are, and each such cell's
  two sides are sewn back vertex for vertex into one shard (:mod:`.seam`): no line of half-cells along it.
* **Release times.** Geodesic distance from the impact (the log map's radius inside its chart, the heat
  method's distance beyond it; Crane, Weischedel & Wardetzky, ACM TOG 2013) over the dicing front's speed.

The output is the layout only: cells as polygons in the flattening's chart, and per-cell release times;
the curved pipeline turns them into shard solids.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import shapely
from scipy.sparse import coo_matrix
from scipy.spatial import cKDTree

from . import dicing, geodesic_pattern
from .chart import Chart
from .flatten import whole
from .surface import Surface

#: Hard core of the far-field seeds, in lattice spacings of the flat pane's N50 (dicing.spacing). Random
#: sequential adsorption of discs of this diameter jams at 0.547 / (pi d^2 / 4) = 1.65 / a^2 seeds per m^2,
#: 1.43 times the lattice's 1.155 / a^2: the target count is reached well before jamming (measured:
#: 1.1 x the target accepted from CANDIDATES candidates per seed).
HARD_CORE = 0.65
#: Area-uniform candidates per wanted far-field seed.
CANDIDATES = 8
#: Seeds this many lattice spacings from a seam (on the glass) are seen from its other side too
#: (:func:`across_seam`): a Voronoi cell's neighbours lie within two spacings of its seed.
GHOST_REACH = 3.0


@dataclasses.dataclass
class DicedLayout:
    """The cells of a diced curved pane: polygons in ``chart`` (the whole pane's flattening) and their release."""

    chart: Chart
    faces: np.ndarray               # (n,) shapely Polygons in chart coordinates (m), counter-clockwise
    release_time: np.ndarray        # (n,) s
    seeds: int                      # seeds laid out (impact rings, edge row, far field)
    groups: np.ndarray | None = None  # (n,) on a seamed chart: the cell of each face (its two sides are one shard)


def dice(surface: Surface, source: int, log_chart: Chart, values, rng: np.random.Generator,
         label: str = "pane", path: np.ndarray | None = None) -> DicedLayout:
    """Seeds and cells of a tempered curved pane (module doc); ``values`` the resolved parameters; ``path`` a
    seam to cut the pane open along if it needs one (:func:`.flatten.whole`)."""
    flat = whole(surface, source, label, path)
    flat_t = flat.surface.triangles             # the mesh's triangles, in the same order (cut open along a seam)
    n50, zone, band = values["n50"], values["dicing_impact_zone"], values["dicing_edge_band"]
    a = dicing.spacing(n50)
    lam = dicing.intensity(n50)
    area3 = surface.triangle_areas()
    rim = _Rim(surface, band)
    fixed_uv, fixed_xyz = [np.zeros((0, 2))], [np.zeros((0, 3))]
    # -- the impact zone's rings, in the geodesic polar chart
    if zone > 0:
        disc = shapely.intersection(shapely.Point(log_chart.uv[source]).buffer(zone, 64), log_chart.polygon)
        if not disc.is_empty:
            ring = dicing.seeds(disc, log_chart.uv[source], n50, zone, 0.0, rng)
            tri = log_chart.locate(ring)
            bary = log_chart.barycentric(ring, tri)
            fixed_uv.append(np.einsum("ik,ikj->ij", bary, flat.uv[flat_t[tri]]))
            fixed_xyz.append(np.einsum("ik,ikj->ij", bary, surface.vertices[surface.triangles[tri]]))
    # -- far-field candidates, area-uniform on the mesh
    est = lam * float(area3.sum())
    m = int(max(64, CANDIDATES * est))
    tri = rng.choice(len(area3), m, p=area3 / area3.sum())
    r1, r2 = np.sqrt(rng.uniform(0.0, 1.0, m)), rng.uniform(0.0, 1.0, m)
    bary = np.stack([1.0 - r1, r1 * (1.0 - r2), r1 * r2], axis=1)
    corners = surface.triangles[tri]
    xyz = np.einsum("ik,ikj->ij", bary, surface.vertices[corners])
    in_zone = _in_zone(log_chart, tri, bary, zone)
    region = ~in_zone
    inner_band = band > 0 and _has_inner(surface, rim, band)
    if inner_band:
        # only candidates in triangles near the rim need their distance: the others are a diameter farther
        vertex_d = rim.distance(surface.vertices, np.inf)
        diameter = np.linalg.norm(surface.vertices[corners] - xyz[:, None], axis=2).max(axis=1)
        near = vertex_d[corners].min(axis=1) < band + diameter
        near_d = rim.distance(xyz[near], 2.0 * band)
        region[np.nonzero(near)[0][near_d < band]] = False
        row_uv, row_xyz = _edge_row(surface, flat, rim, a, band, rng)
        if len(row_uv):
            row_tri = flat.locate(row_uv)
            row_bary = flat.barycentric(row_uv, row_tri)
            keep = ~_in_zone(log_chart, row_tri, row_bary, zone)
            fixed_uv.append(row_uv[keep])
            fixed_xyz.append(row_xyz[keep])
    wanted = int(round(lam * float(area3.sum()) * region.mean()))
    fixed = np.concatenate(fixed_xyz)
    pick = _hard_core(xyz, region, fixed, HARD_CORE * a, wanted)
    uv_far = np.einsum("ik,ikj->ij", bary[pick], flat.uv[flat_t[tri[pick]]])
    points = np.concatenate(fixed_uv + [uv_far])
    # -- cells in the flattening; slivers by the chart's typical scale
    scale = float(np.median(_uv_area(flat) / area3))
    ghosts, origin = across_seam(flat, points, GHOST_REACH * a) if flat.seam is not None else (np.zeros((0, 2)), None)
    every = np.concatenate([points, ghosts])
    depth = np.r_[dicing.boundary_distance(flat.polygon, points), np.zeros(len(ghosts))]   # (ghosts: outside)
    xy, ring_of, ring_shard, _convex, _edge = dicing.tessellate(flat.polygon, every, values["min_shard_area"] * scale,
                                                                depth)
    faces = _polygons(xy, ring_of, ring_shard)
    groups = None
    if origin is not None:                      # each face's seed: the nearest (a Voronoi cell's points are its)
        _d, seed = cKDTree(every).query(shapely.get_coordinates(shapely.point_on_surface(faces)))
        groups = np.where(seed < len(points), seed, np.r_[origin, 0][np.maximum(seed - len(points), 0)])
    release = geodesic_distance(surface, source, log_chart, flat, shapely.get_coordinates(shapely.centroid(faces)))
    return DicedLayout(flat, faces, release / values["dicing_front_speed"], len(points), groups)


def across_seam(flat: Chart, points: np.ndarray, reach: float) -> tuple[np.ndarray, np.ndarray]:
    """The seeds within ``reach`` m (on the glass) of the seam ``flat`` is cut open along, as seen from its other
    side: (ghosts (g, 2) in ``flat``, each ghost's seed index).

    Cut open, the two sides of a seam edge are two edges of the chart; the conformal map from one to the other
    is to first order the similarity that sends the one edge onto the other. A seed near one side, sent through
    it, lies past the other side, outside the chart, where it would be had the chart gone on across the seam:
    Voronoi cells with these ghosts are cut by the seam where the surface's cells are, and a cell's two sides
    (its seed's and its ghost's) are one cell on the glass, sewn back across the seam (:func:`.seam.join`).
    """
    seam = flat.seam
    uv = flat.uv
    n_opened = len(flat.surface.vertices)
    original = np.arange(n_opened)
    original[n_opened - len(flat.copied):] = flat.copied
    ends = original[seam]
    # each seam edge's twin: the other side's edge between the same two mesh vertices, walked the other way
    key = ends[:, 0] * n_opened + ends[:, 1]
    twin_key = ends[:, 1] * n_opened + ends[:, 0]
    order = np.argsort(key)
    twin = order[np.clip(np.searchsorted(key[order], twin_key), 0, len(key) - 1)]
    ok = key[twin] == twin_key
    z0, z1 = (uv[seam[:, k], 0] + 1j * uv[seam[:, k], 1] for k in range(2))
    w0, w1 = (uv[seam[twin, 1 - k], 0] + 1j * uv[seam[twin, 1 - k], 1] for k in range(2))
    turn = (w1 - w0) / (z1 - z0)                                    # z -> w0 + turn (z - z0)
    length3 = np.linalg.norm(flat.surface.vertices[seam[:, 1]] - flat.surface.vertices[seam[:, 0]], axis=1)
    per_metre = np.abs(z1 - z0) / length3                           # the chart's length per metre at the edge
    # distance (on the glass, to first order) from each seed to each seam edge
    p = points[:, 0] + 1j * points[:, 1]
    d = z1 - z0
    s = np.clip(((p[:, None] - z0[None]) * np.conj(d[None])).real / np.abs(d[None]) ** 2, 0.0, 1.0)
    gap = np.abs(p[:, None] - (z0[None] + s * d[None])) / per_metre[None]
    gap[:, ~ok] = np.inf
    edge = np.argmin(gap, axis=1)
    near = np.nonzero(gap[np.arange(len(p)), edge] < reach)[0]
    k = edge[near]
    ghost = w0[k] + turn[k] * (p[near] - z0[k])
    ghost = np.stack([ghost.real, ghost.imag], axis=1)
    shapely.prepare(flat.polygon)
    outside = ~shapely.contains_xy(flat.polygon, ghost[:, 0], ghost[:, 1])
    return ghost[outside], near[outside]


def geodesic_distance(surface: Surface, source: int, log_chart: Chart, chart: Chart, uv: np.ndarray) -> np.ndarray:
    """Geodesic distance (m) from the impact to points ``uv`` of ``chart``: the log map's radius where it is
    one-to-one, the heat method's distance elsewhere."""
    import potpourri3d

    tri = chart.locate(uv)
    bary = chart.barycentric(uv, tri)
    corners = surface.triangles[tri]
    heat = np.asarray(potpourri3d.MeshHeatMethodDistanceSolver(surface.vertices, surface.triangles)
                      .compute_distance(int(source)), float)
    out = np.einsum("ik,ik->i", bary, heat[corners])
    inside = log_chart.inside[tri]
    log_uv = np.einsum("ik,ikj->ij", bary[inside], log_chart.uv[corners[inside]])
    out[inside] = np.linalg.norm(log_uv - log_chart.uv[source], axis=1)
    return out


def _in_zone(log_chart: Chart, tri: np.ndarray, bary: np.ndarray, zone: float) -> np.ndarray:
    """Points (triangle, barycentric) that the impact zone's rings cover: in the log chart, within ``zone``."""
    out = np.zeros(len(tri), bool)
    if zone <= 0:
        return out
    inside = log_chart.inside[tri]
    uv = np.einsum("ik,ikj->ij", bary[inside], log_chart.uv[log_chart.surface.triangles[tri[inside]]])
    out[inside] = np.linalg.norm(uv - log_chart.uv[log_chart.source], axis=1) < zone
    return out


def _hard_core(points: np.ndarray, allowed: np.ndarray, fixed: np.ndarray, radius: float, count: int) -> np.ndarray:
    """Indices of the first ``count`` seeds of random sequential adsorption over ``points`` in their order.

    A candidate is kept if no kept candidate before it, and no ``fixed`` point, lies within ``radius``. The
    kept set is the lexicographically first maximal independent set of the hard-core graph, found in parallel
    rounds (every candidate that precedes all its live neighbours is kept; its neighbours die).
    """
    n = len(points)
    alive = allowed.copy()
    if len(fixed) and n:
        d, _ = cKDTree(fixed).query(points, distance_upper_bound=radius)
        alive &= ~np.isfinite(d)
    pairs = cKDTree(points).query_pairs(radius, output_type="ndarray")
    graph = coo_matrix((np.ones(2 * len(pairs), np.int8), (np.r_[pairs[:, 0], pairs[:, 1]],
                                                           np.r_[pairs[:, 1], pairs[:, 0]])), shape=(n, n)).tocsr()
    starts, j = graph.indptr[:-1], graph.indices.astype(np.int64)
    i = np.repeat(np.arange(n), np.diff(graph.indptr))
    has = np.diff(graph.indptr) > 0
    kept = np.zeros(n, bool)
    index = np.arange(n)
    while alive.any():
        live = np.where(alive[i] & alive[j], j, n)
        low = np.full(n, n)
        if len(i):
            low[has] = np.minimum.reduceat(live, starts[has])
        win = alive & (index < low)
        kept |= win
        alive &= ~win
        alive[j[win[i]]] = False
    return np.nonzero(kept)[0][:count]


class _Rim:
    """The rim as dense samples (1/50 of the edge band apart): 3-D distance to it by a k-d tree."""

    def __init__(self, surface: Surface, band: float):
        segments = surface.vertices[surface.boundary_edges()]
        step = max(band, 1e-4) / 50.0
        pieces = []
        for a, b in segments:
            k = max(1, int(math.ceil(np.linalg.norm(b - a) / step)))
            s = np.arange(k)[:, None] / k
            pieces.append(a + s * (b - a))
        self.tree = cKDTree(np.concatenate(pieces)) if pieces else None
        self.step = step

    def distance(self, points: np.ndarray, upper: float) -> np.ndarray:
        """Distance (m) from each point to the rim, ``upper`` where it is farther (to half a sample spacing)."""
        if self.tree is None:
            return np.full(len(points), upper)
        d, _ = self.tree.query(points, distance_upper_bound=upper)
        return np.minimum(d, upper)


def _has_inner(surface: Surface, rim: _Rim, band: float) -> bool:
    """Is any of the glass farther than ``band`` from the rim (else the flat rule: no edge row)."""
    return bool(np.any(rim.distance(surface.vertices, 2.0 * band) > band))


def _edge_row(surface: Surface, flat: Chart, rim: _Rim, a: float, band: float, rng: np.random.Generator):
    """Seeds ``a`` apart along the iso-line of rim distance at the flat row depth: (uv in ``flat``, 3-D points)."""
    depth = dicing.row_depth(a, band)
    value = rim.distance(surface.vertices, 2.0 * band) - depth
    loops = iso_lines(surface, value)
    out_uv = []
    local = np.sqrt(_uv_area(flat) / surface.triangle_areas())
    seamed = flat.seam is not None              # the chart's vertices are not the mesh's: seeds are placed in 3-D
    for xyz_w, uv_w in ((lp @ surface.vertices, None if seamed else lp @ flat.uv) for lp in loops):
        seg = np.linalg.norm(np.diff(xyz_w, axis=0), axis=1)
        length = float(seg.sum())
        count = max(3, int(round(length / a)))
        at = (np.arange(count) + rng.uniform(0.0, 1.0) + rng.uniform(-dicing.JITTER, dicing.JITTER, count))
        s = np.mod(at * (length / count), length)
        cum = np.r_[0.0, np.cumsum(seg)]
        k = np.clip(np.searchsorted(cum, s, side="right") - 1, 0, len(seg) - 1)
        f = ((s - cum[k]) / np.maximum(seg[k], 1e-300))[:, None]
        if seamed:
            tri, bary = geodesic_pattern.locate(flat.surface, xyz_w[k] + f * (xyz_w[k + 1] - xyz_w[k]))
            out_uv.append(np.einsum("ik,ikj->ij", bary, flat.uv[flat.surface.triangles[tri]]))
        else:
            out_uv.append(uv_w[k] + f * (uv_w[k + 1] - uv_w[k]))
    if not out_uv:
        return np.zeros((0, 2)), np.zeros((0, 3))
    uv = np.concatenate(out_uv)
    tri = flat.locate(uv)
    r = dicing.JITTER * a * local[tri] * np.sqrt(rng.uniform(0.0, 1.0, len(uv)))
    phi = rng.uniform(0.0, 2 * math.pi, len(uv))
    uv = uv + np.stack([r * np.cos(phi), r * np.sin(phi)], axis=1)
    shapely.prepare(flat.polygon)
    keep = shapely.contains_xy(flat.polygon, uv[:, 0], uv[:, 1])
    uv = uv[keep]
    points, _normals = flat.lift(uv)
    return uv, points


def iso_lines(surface: Surface, value: np.ndarray) -> list:
    """Closed polylines where the vertex field ``value`` crosses 0 (marching triangles).

    Each polyline is a sparse (K + 1, V) matrix of vertex weights (its points are ``weights @ vertices``,
    and ``weights @ uv`` in any chart), first point repeated at the end; open pieces that end on the rim
    are returned open.
    """
    from scipy.sparse import csr_matrix

    t = surface.triangles
    above = value >= 0.0
    edges = np.sort(np.concatenate([t[:, [0, 1]], t[:, [1, 2]], t[:, [2, 0]]]), axis=1)
    tri = np.tile(np.arange(len(t)), 3)
    cross = above[edges[:, 0]] != above[edges[:, 1]]
    edges, tri = edges[cross], tri[cross]
    n = len(surface.vertices)
    key = edges[:, 0] * n + edges[:, 1]
    # every crossed triangle has two crossed edges: link them
    by_tri: dict[int, list[int]] = {}
    for e, f in zip(key.tolist(), tri.tolist()):
        by_tri.setdefault(f, []).append(e)
    links: dict[int, list[int]] = {}
    for pair in by_tri.values():
        if len(pair) == 2:
            links.setdefault(pair[0], []).append(pair[1])
            links.setdefault(pair[1], []).append(pair[0])
    seen: set[int] = set()
    loops = []
    ends = [k for k, v in links.items() if len(v) == 1]
    for start in ends + list(links):
        if start in seen:
            continue
        chain = [start]
        seen.add(start)
        prev, cur = None, start
        while True:
            nxt = [k for k in links[cur] if k != prev and k not in seen]
            if not nxt:
                if len(links[cur]) == 2 and start in links[cur] and len(chain) > 2:
                    chain.append(start)                 # closed
                break
            prev, cur = cur, nxt[0]
            chain.append(cur)
            seen.add(cur)
        if len(chain) < 2:
            continue
        chain = np.array(chain, np.int64)
        va, vb = chain // n, chain % n
        fa, fb = value[va], value[vb]
        s = fa / (fa - fb)
        rows = np.repeat(np.arange(len(chain)), 2)
        loops.append(csr_matrix((np.stack([1.0 - s, s], axis=1).ravel(), (rows, np.stack([va, vb], 1).ravel())),
                                shape=(len(chain), n)))
    return loops


def _uv_area(chart: Chart) -> np.ndarray:
    c = chart.uv[chart.surface.triangles]
    return 0.5 * np.abs((c[:, 1, 0] - c[:, 0, 0]) * (c[:, 2, 1] - c[:, 0, 1])
                        - (c[:, 1, 1] - c[:, 0, 1]) * (c[:, 2, 0] - c[:, 0, 0]))


def _polygons(xy: np.ndarray, ring_of: np.ndarray, ring_shard: np.ndarray) -> np.ndarray:
    """Packed rings (as :func:`.dicing.tessellate` gives them) as oriented shapely Polygons, one per shard."""
    rings = shapely.linearrings(xy, indices=ring_of)
    first = np.r_[True, ring_shard[1:] != ring_shard[:-1]]
    shells = rings[first]
    if first.all():
        faces = shapely.polygons(shells)
    else:
        faces = shapely.polygons(shells, holes=rings[~first], indices=ring_shard[~first])
    return shapely.orient_polygons(faces, exterior_cw=False)
