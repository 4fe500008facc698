"""Geodesic polar chart of a mid-surface around an impact: the discrete log map, and its inverse.

The log map sends a surface point to (geodesic distance, direction at the impact) written as a 2-D
vector; it is an isometry at the impact and keeps every geodesic radius exactly (Sharp, Soliman and
Crane, "The Vector Heat Method", ACM TOG 2019, computed here with potpourri3d's implementation). The chart
is the set of triangles around the impact where that map is one-to-one: it ends before the cut locus
(where geodesics from the impact meet again, e.g. the far side of a bottle). The surface beyond it is
not reached by cracks (they are clipped at the chart's edge).
"""

from __future__ import annotations

import dataclasses

import numpy as np
import shapely
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components

from .errors import FractureError
from .surface import Surface

#: A triangle whose chart area differs from its surface area by more than this factor is left out of the chart.
MAX_AREA_DISTORTION = 3.0


@dataclasses.dataclass
class Chart:
    """The surface with the impact as vertex ``source``, its chart coordinates and the chart triangles."""

    surface: Surface
    normals: np.ndarray             # (V, 3) unit vertex normals
    uv: np.ndarray                  # (V, 2) log map (m): geodesic radius and direction
    source: int                     # impact vertex
    inside: np.ndarray              # (T,) bool: triangle belongs to the chart
    polygon: shapely.Polygon        # union of the chart triangles in uv (m)
    seam: np.ndarray | None = None  # (S, 2) directed rim edges of ``surface`` that a seam cut open: glass, not rim
    cut: np.ndarray | None = None   # with ``seam``: the seam as a path of the uncut mesh's vertex ids (rim first)
    copied: np.ndarray | None = None  # with ``seam``: the uncut mesh's vertex of each vertex appended by the cut

    def lift(self, uv: np.ndarray, triangle: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
        """Mid-surface points (m) and normals of chart points ``uv`` (K, 2): barycentric in their triangle.

        The normal is the barycentric blend of the unit vertex normals, not renormalised, so that the
        glass's faces ``p +- h/2 n`` are affine in every triangle (a shard cap lies exactly on them).
        """
        uv = np.asarray(uv, float).reshape(-1, 2)
        tri = self.locate(uv) if triangle is None else np.asarray(triangle)
        bary = self.barycentric(uv, tri)
        corners = self.surface.triangles[tri]
        points = np.einsum("ik,ikj->ij", bary, self.surface.vertices[corners])
        normals = np.einsum("ik,ikj->ij", bary, self.normals[corners])
        return points, normals

    def barycentric(self, uv: np.ndarray, tri: np.ndarray) -> np.ndarray:
        corners = self.uv[self.surface.triangles[tri]]                      # (K, 3, 2)
        a, b, c = corners[:, 0], corners[:, 1], corners[:, 2]
        v0, v1, v2 = b - a, c - a, uv - a
        den = v0[:, 0] * v1[:, 1] - v1[:, 0] * v0[:, 1]
        l1 = (v2[:, 0] * v1[:, 1] - v1[:, 0] * v2[:, 1]) / den
        l2 = (v0[:, 0] * v2[:, 1] - v2[:, 0] * v0[:, 1]) / den
        return np.stack([1.0 - l1 - l2, l1, l2], axis=1)

    def locate(self, uv: np.ndarray) -> np.ndarray:
        """The chart triangle holding each point (the one with the largest smallest barycentric weight)."""
        ids = np.nonzero(self.inside)[0]
        tree = shapely.STRtree(shapely.polygons(self.uv[self.surface.triangles[ids]]))
        pts, hit = tree.query(shapely.points(uv), predicate="dwithin", distance=1e-9)
        tri = ids[hit]
        score = self.barycentric(uv[pts], tri).min(axis=1)
        out = np.full(len(uv), -1, np.int64)
        best = np.full(len(uv), -np.inf)
        order = np.argsort(score)                                           # later (better) wins
        out[pts[order]] = tri[order]
        best[pts[order]] = score[order]
        lost = np.nonzero(out < 0)[0]
        if len(lost):                                                       # a crack's overshoot past the edge
            _pts, near = tree.query_nearest(shapely.points(uv[lost]), all_matches=False)
            out[lost] = ids[near]
        if np.any(out < 0):
            raise FractureError(f"internal: {int(np.sum(out < 0))} chart points lie off the chart")
        return out


def insert_point(surface: Surface, point: np.ndarray) -> tuple[Surface, int, float]:
    """The surface with its closest point to ``point`` made a vertex: (surface, vertex, signed offset along n).

    A point at a vertex reuses it; on an edge it splits the edge and both triangles; else its triangle in three.
    """
    import trimesh.triangles

    v, t = surface.vertices, surface.triangles
    corners = v[t]
    closest = trimesh.triangles.closest_point(corners, np.repeat(point[None, :], len(t), axis=0))
    dist = np.linalg.norm(closest - point, axis=1)
    k = int(np.argmin(dist))
    q = closest[k]
    normals = surface.normals()
    target = point
    for _ in range(4):          # the mid-surface point whose interpolated normal passes through ``point``
        bary = trimesh.triangles.points_to_barycentric(corners[k:k + 1], q[None, :])[0]
        bary = np.clip(bary, 0.0, None)
        bary /= bary.sum()
        n_q = bary @ normals[t[k]]
        n_q /= np.linalg.norm(n_q)
        offset = float(np.dot(point - q, n_q))
        target = point - offset * n_q
        closest = trimesh.triangles.closest_point(corners, np.repeat(target[None, :], len(t), axis=0))
        k = int(np.argmin(np.linalg.norm(closest - target, axis=1)))
        q = closest[k]
    bary = trimesh.triangles.points_to_barycentric(corners[k:k + 1], q[None, :])[0]
    bary = np.clip(bary, 0.0, None)
    bary /= bary.sum()
    offset = float(np.dot(point - q, bary @ normals[t[k]]) / np.linalg.norm(bary @ normals[t[k]]))
    tol = 1e-3
    if bary.max() > 1.0 - tol:
        return surface, int(t[k, int(np.argmax(bary))]), offset
    vertices = np.vstack([v, q[None, :]])
    s = len(v)
    # the new vertex keeps the normals' blend there, not renormalised: the glass's faces p +- h/2 n over the split
    # triangles are then the triangle's own (affine, as Chart.lift makes them), with no kink at the impact
    field = np.vstack([normals, (bary @ normals[t[k]])[None, :]])
    small = int(np.argmin(bary))
    if bary[small] < tol:                                   # on the edge opposite corner `small`
        a, b = t[k, (small + 1) % 3], t[k, (small + 2) % 3]
        uses = (np.roll(t, -1, axis=1) == b) & (t == a)      # triangles with directed edge a -> b
        uses |= (np.roll(t, -1, axis=1) == a) & (t == b)     # and with b -> a (the neighbour)
        hit = np.nonzero(uses.any(axis=1))[0]
        keep = np.ones(len(t), bool)
        keep[hit] = False
        new = [t[keep]]
        for f in hit:
            tri = t[f]
            j = int(np.nonzero(uses[f])[0][0])               # the edge starts at corner j
            p0, p1, p2 = tri[j], tri[(j + 1) % 3], tri[(j + 2) % 3]
            new.append(np.array([[p0, s, p2], [s, p1, p2]]))
        return Surface(vertices, np.concatenate(new), field), s, offset
    a, b, c = t[k]
    keep = np.ones(len(t), bool)
    keep[k] = False
    new = np.concatenate([t[keep], np.array([[a, b, s], [b, c, s], [c, a, s]])])
    return Surface(vertices, new, field), s, offset


def chart(surface: Surface, source: int) -> Chart:
    """The geodesic polar chart around vertex ``source``, or FractureError if none can be made."""
    import potpourri3d

    solver = potpourri3d.MeshVectorHeatSolver(surface.vertices, surface.triangles)
    uv = np.asarray(solver.compute_log_map(int(source), strategy="AffineAdaptive"), float)
    if not np.all(np.isfinite(uv)):
        raise FractureError("internal: the log map of the pane's mesh has non-finite values (is the mesh connected?)")
    uv -= uv[source]
    tris = surface.triangles
    c = uv[tris]
    signed = 0.5 * ((c[:, 1, 0] - c[:, 0, 0]) * (c[:, 2, 1] - c[:, 0, 1])
                    - (c[:, 1, 1] - c[:, 0, 1]) * (c[:, 2, 0] - c[:, 0, 0]))
    around = np.any(tris == source, axis=1)
    if signed[around].sum() < 0:                           # make the chart counter-clockwise about the normal
        uv[:, 1] = -uv[:, 1]
        signed = -signed
    area3 = surface.triangle_areas()
    ratio = signed / area3
    # The log map is trusted where its radius agrees with the heat-method geodesic distance and no
    # triangle folds over: the first disagreement or fold (by geodesic distance) ends the chart.
    distance = np.asarray(potpourri3d.MeshHeatMethodDistanceSolver(surface.vertices, tris).compute_distance(
        int(source)), float)
    radius = np.linalg.norm(uv, axis=1)
    edge = float(np.sqrt(np.median(area3)))
    wrong = np.abs(radius - distance) > 0.2 * distance + 2.0 * edge
    folded = ratio <= 0.0
    corner_d = distance[tris]
    stops = np.r_[distance[wrong], corner_d[folded].min(axis=1)]
    limit = float(stops.min()) if len(stops) else np.inf
    bad = folded | (ratio < 1.0 / MAX_AREA_DISTORTION) | (ratio > MAX_AREA_DISTORTION)   # left out one by one
    corner_r = corner_d
    adjacency = _triangle_adjacency(tris, len(surface.vertices))
    normals = surface.normals()
    for _attempt in range(12):
        inside = corner_r.max(axis=1) < limit if np.isfinite(limit) else np.ones(len(tris), bool)
        inside &= ~bad
        inside = _component(adjacency, inside, np.nonzero(around)[0])
        polys = shapely.polygons(c[inside])
        polygon = shapely.coverage_union_all(polys)
        total = float(signed[inside].sum())
        if (polygon.geom_type == "Polygon" and polygon.is_valid
                and abs(polygon.area - total) <= 1e-9 * total and around[inside].sum() == around.sum()):
            return Chart(surface, normals, uv, int(source), inside, shapely.orient_polygons(polygon))
        limit = 0.85 * (limit if np.isfinite(limit) else float(distance.max()))
    raise FractureError("the pane's mesh has no one-to-one geodesic chart around the impact "
                        "(too coarse or folded near the impact?)")


def _triangle_adjacency(tris: np.ndarray, n_vertices: int):
    """Sparse adjacency of triangles sharing an edge."""
    edges = np.sort(np.concatenate([tris[:, [0, 1]], tris[:, [1, 2]], tris[:, [2, 0]]]), axis=1)
    owner = np.tile(np.arange(len(tris)), 3)
    key = edges[:, 0] * n_vertices + edges[:, 1]
    order = np.argsort(key, kind="stable")
    key, owner = key[order], owner[order]
    same = key[1:] == key[:-1]
    i, j = owner[:-1][same], owner[1:][same]
    n = len(tris)
    return coo_matrix((np.ones(2 * len(i)), (np.r_[i, j], np.r_[j, i])), shape=(n, n)).tocsr()


def _component(adjacency, mask: np.ndarray, seeds: np.ndarray) -> np.ndarray:
    """The triangles of ``mask`` connected (through ``mask``) to any of ``seeds``."""
    idx = np.nonzero(mask)[0]
    if len(idx) == 0:
        return mask
    sub = adjacency[idx][:, idx]
    _n, labels = connected_components(sub, directed=False)
    pos = np.searchsorted(idx, seeds)
    ok = (pos < len(idx)) & (idx[np.minimum(pos, len(idx) - 1)] == seeds)
    wanted = np.unique(labels[pos[ok]])
    out = np.zeros_like(mask)
    out[idx[np.isin(labels, wanted)]] = True
    return out
