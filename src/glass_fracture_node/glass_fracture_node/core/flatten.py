"""One chart of a whole disc-like mid-surface: a conformal flattening (least-squares conformal map).

A glass type whose pattern covers the whole pane (tempered glass dices everywhere) needs coordinates on
all of it, not only on the impact's injective log-map chart. A surface with the topology of a disc (one
rim, no handles: a side window, a windshield, a lamp globe with its opening, a bottle with its mouth) has
a one-to-one flattening. The least-squares conformal map (Levy, Petitjean, Ray & Maillot, "Least squares
conformal maps for automatic texture atlas generation", SIGGRAPH 2002) keeps angles, so a small circle
on the glass stays a circle in the chart, scaled by the local factor; a developable pane (a cylinder
section) flattens isometrically. If it folds a triangle, Tutte's embedding with mean-value weights onto a
circle (Floater, "Mean value coordinates", CAGD 2003), which cannot fold, is used instead.

The result is a :class:`.chart.Chart` whose ``inside`` is every triangle: the curved pipeline's overlay and
lifting work on it unchanged. A long tube closed at one end (a bottle) has no such map (its base shrinks
past double precision); it is flattened cut open along a seam (:func:`seamed`), sewn back by :mod:`.seam`, and
so is a tube open at both ends (two rims: an annulus, no flattening at all), cut from rim to rim.
"""

from __future__ import annotations

import math

import numpy as np
import shapely
from scipy.sparse import coo_matrix
from scipy.sparse.linalg import spsolve

from .chart import Chart
from .errors import FractureError
from .surface import Surface


def rim_loops(surface: Surface) -> list[np.ndarray]:
    """The rim as closed loops of vertex ids (each in the triangles' winding order)."""
    edges = surface.boundary_edges()
    nxt = dict(zip(edges[:, 0].tolist(), edges[:, 1].tolist()))
    if len(nxt) != len(edges):
        raise FractureError("the pane's mesh rim touches itself at a vertex (accepted: a rim of simple loops)")
    loops, seen = [], set()
    for start in edges[:, 0].tolist():
        if start in seen:
            continue
        loop = [start]
        seen.add(start)
        v = nxt[start]
        while v != start:
            loop.append(v)
            seen.add(v)
            v = nxt[v]
        loops.append(np.array(loop, np.int64))
    return loops


def euler_characteristic(surface: Surface) -> int:
    """V - E + F of the mesh (1: a disc, 0: a tube open at both ends)."""
    t = surface.triangles
    edges = np.unique(np.sort(np.concatenate([t[:, [0, 1]], t[:, [1, 2]], t[:, [2, 0]]]), axis=1), axis=0)
    return len(np.unique(t)) - len(edges) + len(t)


def is_tube(surface: Surface) -> bool:
    """Is the surface a tube open at both ends (two rim loops, Euler characteristic 0: an annulus)?"""
    return len(rim_loops(surface)) == 2 and euler_characteristic(surface) == 0


def check_disc(surface: Surface, label: str = "pane") -> np.ndarray:
    """The rim loop of a disc-like surface (one rim, Euler characteristic 1), or FractureError naming what is not."""
    euler = euler_characteristic(surface)
    loops = rim_loops(surface)
    if len(loops) != 1 or euler != 1:
        raise FractureError(f"pane '{label}': a pattern over the whole curved pane needs a mesh with the topology of a "
                            f"disc (one rim, no handles); this one has {len(loops)} rim loop(s) and Euler "
                            f"characteristic {euler} (accepted: 1 loop, 1)")
    return loops[0]


def flatten(surface: Surface, source: int, label: str = "pane") -> Chart:
    """The whole surface in one chart (m, scaled to the surface's area): LSCM, or Tutte if LSCM folds."""
    rim = check_disc(surface, label)
    uv = _lscm(surface, rim)
    if not _injective(surface, uv):
        uv = _tutte(surface, rim)
        if not _injective(surface, uv):
            raise FractureError(f"pane '{label}': a pattern over the whole curved pane needs one flat chart of it, "
                                "and this mesh flattens only with a fold or a scale under 1e-6 of the rim's (a long "
                                "closed tube such as a bottle; accepted: a window-, shell- or globe-like pane)")
    area3 = surface.triangle_areas()
    uv *= math.sqrt(area3.sum() / _signed(surface, uv).sum())          # the chart's area is the glass's
    uv -= uv[source]
    polygon = shapely.orient_polygons(shapely.Polygon(uv[rim]))
    return Chart(surface, surface.normals(), uv, int(source), np.ones(len(surface.triangles), bool), polygon)


#: The seam keeps this many mesh edges (median length) away from the impact, along the mesh.
SEAM_CLEARANCE = 3.0


def whole(surface: Surface, source: int, label: str = "pane", path: np.ndarray | None = None) -> Chart:
    """The whole surface in one chart: :func:`flatten`, or for a disc-like pane that flattens only with a fold or
    a vanishing scale (a bottle: a long tube closed at one end), and for a tube open at both ends, :func:`seamed`
    (along ``path`` if given: the ``cut`` of another chart of a surface with the same vertex ids, such as another
    ply of a laminate)."""
    if is_tube(surface):
        return seamed(surface, source, None, label, path)
    if path is not None:
        return seamed(surface, source, check_disc(surface, label), label, path)
    try:
        return flatten(surface, source, label)
    except FractureError:
        rim = check_disc(surface, label)
        return seamed(surface, source, rim, label)


def seamed(surface: Surface, source: int, rim: np.ndarray | None, label: str = "pane",
           path: np.ndarray | None = None) -> Chart:
    """The surface cut open along a seam far from the impact, flattened (LSCM) into one chart (m).

    The seam is the shortest path of mesh edges from the vertex deepest inside the surface (farthest from
    the rim) to the rim vertex farthest from the impact, both along the mesh and clear of the impact: on a
    bottle, from the centre of its base across to the far side and up that side to the mouth. Cut open
    there, a long tube closed at one end unrolls with a bounded scale (the bottle of the tests: 0.34 to 3.0
    times its median, linear).
    The chart's surface is the cut-open mesh (the seam's vertices but the deepest one doubled, appended
    after the mesh's own, triangles in the same order); ``Chart.seam`` lists its new rim edges, which are
    glass, not the pane's rim: the shards either side of it are sewn vertex for vertex (:mod:`.seam`), and
    ``Chart.cut`` the seam's path of vertex ids. A given ``path`` (rim vertex first) is used as the seam instead.
    A tube open at both ends (``rim`` None) is cut along the shortest path from one rim to the other's vertex
    farthest from the impact (every vertex of it doubled, both ends being on the rim): it unrolls into a band.
    """
    v, t = surface.vertices, surface.triangles
    n = len(v)
    through = rim is None                       # a tube: the seam runs from rim to rim
    if path is None:
        path = _tube_path(surface, source) if through else _seam_path(surface, source, rim)
    path = np.asarray(path, np.int64)
    if int(source) in path.tolist():
        raise FractureError(f"pane '{label}': the impact lies on the seam that opens the pane into one chart")
    cut = _cut_open(t, n, path, through)
    copies = path if through else path[:-1]
    opened = Surface(np.vstack([v, v[copies]]), cut, np.vstack([surface.normals(), surface.normals()[copies]]))
    loops = rim_loops(opened)
    if len(loops) != 1:
        raise FractureError(f"pane '{label}': cutting the pane open along a seam left {len(loops)} rim loops")
    uv = _lscm(opened, loops[0])
    if not _injective(opened, uv):
        raise FractureError(f"pane '{label}': a pattern over the whole curved pane needs one flat chart of it, and "
                            "this mesh flattens only with a fold, even cut open along a seam (accepted: a window-, "
                            "shell-, globe- or bottle-like pane)")
    uv *= math.sqrt(opened.triangle_areas().sum() / _signed(opened, uv).sum())
    uv -= uv[source]
    polygon = shapely.orient_polygons(shapely.Polygon(uv[loops[0]]))
    # the seam's rim edges: both ends on the seam (the pane's own rim edges have at most one end there)
    on_seam = np.zeros(len(opened.vertices), bool)
    on_seam[path] = True
    on_seam[n:] = True
    boundary = opened.boundary_edges()
    seam = boundary[on_seam[boundary[:, 0]] & on_seam[boundary[:, 1]]]
    return Chart(opened, opened.normals(), uv, int(source), np.ones(len(t), bool), polygon, seam, path, copies)


def _graphs(surface: Surface, source: int):
    """The mesh's edge graph (csr, edge lengths m), the same with edges near the impact barred (within
    :data:`SEAM_CLEARANCE` mesh edges), distances from the impact (m), and which vertices are clear of it."""
    from scipy.sparse.csgraph import dijkstra

    v, t = surface.vertices, surface.triangles
    n = len(v)
    edges = np.unique(np.sort(np.concatenate([t[:, [0, 1]], t[:, [1, 2]], t[:, [2, 0]]]), axis=1), axis=0)
    length = np.linalg.norm(v[edges[:, 1]] - v[edges[:, 0]], axis=1)

    def graph(w):
        return coo_matrix((np.r_[w, w], (np.r_[edges[:, 0], edges[:, 1]], np.r_[edges[:, 1], edges[:, 0]])),
                          shape=(n, n)).tocsr()

    plain = graph(length)
    from_impact = dijkstra(plain, indices=int(source))
    clear = from_impact > SEAM_CLEARANCE * float(np.median(length))
    return plain, graph(length * np.where(clear[edges].all(axis=1), 1.0, 1e9)), from_impact, clear


def _tube_path(surface: Surface, source: int) -> np.ndarray:
    """The seam of a tube open at both ends: the shortest path from one rim loop to the other's vertex farthest
    from the impact, clear of the impact (rim vertex first, ending on the other rim), as vertex ids."""
    from scipy.sparse.csgraph import dijkstra

    first, second = rim_loops(surface)
    _plain, graph, from_impact, _clear = _graphs(surface, source)
    end = int(second[np.argmax(from_impact[second])])
    dist, pred = dijkstra(graph, indices=end, return_predecessors=True)
    start = int(first[np.argmin(dist[first])])
    path = [start]
    while path[-1] != end:
        path.append(int(pred[path[-1]]))
    path = np.array(path, np.int64)
    # from where it leaves the first rim to where it first meets the second
    on_first, on_second = np.isin(path, first), np.isin(path, second)
    path = path[int(np.nonzero(on_first)[0].max()):]
    return path[:int(np.nonzero(np.isin(path, second))[0].min()) + 1] if on_second.any() else path


def _seam_path(surface: Surface, source: int, rim: np.ndarray) -> np.ndarray:
    """The seam of :func:`seamed` (rim vertex first, the deepest vertex last), as vertex ids."""
    from scipy.sparse.csgraph import dijkstra

    plain, graph, from_impact, clear = _graphs(surface, source)
    from_rim = dijkstra(plain, indices=rim, min_only=True)
    deep = int(np.argmax(np.where(clear, from_rim, -1.0)))
    end = int(rim[np.argmax(from_impact[rim])])
    _d, pred = dijkstra(graph, indices=end, return_predecessors=True)
    path = [deep]
    while path[-1] != end:
        path.append(int(pred[path[-1]]))
    path = np.array(path[::-1], np.int64)                           # rim -> deep
    on_rim = np.isin(path, rim)
    path = path[int(np.nonzero(on_rim)[0].max()):]                  # from where it leaves the rim
    return path


def _cut_open(t: np.ndarray, n: int, path: np.ndarray, through: bool = False) -> np.ndarray:
    """Triangles with the seam ``path`` (rim vertex first) cut open: the triangles left of it take copies
    ``n + k`` of its vertices ``path[k]`` (all but the last, where the seam ends inside the glass; ``through``:
    all, the seam running from rim to rim).

    Round each seam vertex, its triangles' corners there are joined across the edges through it that are not
    seam edges; the seam splits them into two wedges, and the wedge of the triangle left of the seam's edge
    leaving the vertex (arriving, at a through seam's last) takes the copy.
    """
    from scipy.sparse.csgraph import connected_components

    out = t.copy()
    copied = path if through else path[:-1]
    row = np.full(n, -1, np.int64)
    row[copied] = np.arange(len(copied))
    seam_keys = np.minimum(path[:-1], path[1:]) * n + np.maximum(path[:-1], path[1:])
    # directed edges a -> b of corner j (a = t[:, j]) and the triangle walking each one back
    a, b = t.ravel(), t[:, [1, 2, 0]].ravel()
    corner = np.arange(len(a))                                    # corner id: triangle * 3 + j
    key, back = a * n + b, b * n + a
    order = np.argsort(key)
    pos = np.clip(np.searchsorted(key[order], back), 0, len(key) - 1)
    twin = order[pos]
    inner = (key[twin] == back) & ~np.isin(np.minimum(a, b) * n + np.maximum(a, b), seam_keys)
    # an inner edge a -> b of corner c and its twin b -> a of corner d join, at a, c with d's successor corner,
    # and at b, c's successor with d
    c, d = corner[inner], twin[inner]
    first = np.r_[c, _next_corner(c)]
    second = np.r_[_next_corner(d), d]
    on = row[a[first]] >= 0
    m = len(a)
    graph = coo_matrix((np.ones(int(on.sum())), (first[on], second[on])), shape=(m, m))
    _count, label = connected_components(graph, directed=False)
    # the wedge left of the seam at path[k]: the corner at path[k] of the triangle with edge path[k] -> path[k + 1]
    leaving = np.searchsorted(key[order], path[:-1] * n + path[1:])
    start = order[np.clip(leaving, 0, len(key) - 1)]
    if through:                                 # the last vertex: the corner at it of the edge arriving there
        start = np.r_[start, _next_corner(start[-1:])]
    wedge_label = np.full(label.max() + 1, -1, np.int64)
    wedge_label[label[start]] = np.arange(len(start))
    wedge = wedge_label[label]
    take = (wedge >= 0) & (row[a] >= 0)
    flat = out.ravel()
    flat[take] = n + wedge[take]
    return flat.reshape(t.shape)


def _next_corner(corner: np.ndarray) -> np.ndarray:
    """The next corner (triangle * 3 + j) of the same triangle."""
    return corner - corner % 3 + (corner % 3 + 1) % 3


def _signed(surface: Surface, uv: np.ndarray) -> np.ndarray:
    c = uv[surface.triangles]
    return 0.5 * ((c[:, 1, 0] - c[:, 0, 0]) * (c[:, 2, 1] - c[:, 0, 1])
                  - (c[:, 1, 1] - c[:, 0, 1]) * (c[:, 2, 0] - c[:, 0, 0]))


def _injective(surface: Surface, uv: np.ndarray) -> bool:
    if not np.all(np.isfinite(uv)):
        return False
    signed = _signed(surface, uv)
    if signed.sum() < 0:
        uv[:, 1] = -uv[:, 1]
        signed = -signed
    if not np.all(signed > 1e-12 * signed.sum()):            # folded, or shrunk past double precision
        return False
    return bool(shapely.Polygon(uv[rim_loops(surface)[0]]).is_valid)


def _lscm(surface: Surface, rim: np.ndarray) -> np.ndarray:
    """Least-squares conformal map with two rim vertices pinned (the farthest pair of a rim sample)."""
    v, t = surface.vertices, surface.triangles
    n = len(v)
    p0, p1, p2 = v[t[:, 0]], v[t[:, 1]], v[t[:, 2]]
    e1 = p1 - p0
    e1 /= np.linalg.norm(e1, axis=1)[:, None]
    normal = np.cross(p1 - p0, p2 - p0)
    area2 = np.linalg.norm(normal, axis=1)
    e2 = np.cross(normal / area2[:, None], e1)
    local = np.stack([np.stack([np.einsum("ij,ij->i", p - p0, e1), np.einsum("ij,ij->i", p - p0, e2)], axis=1)
                      for p in (p0, p1, p2)], axis=1)                   # (T, 3, 2)
    scale = 1.0 / np.sqrt(area2)
    rows, cols, vals = [], [], []
    tri = np.arange(len(t))
    for j in range(3):
        a, b = local[:, (j + 1) % 3], local[:, (j + 2) % 3]
        wr, wi = (b[:, 0] - a[:, 0]) * scale, (b[:, 1] - a[:, 1]) * scale
        # real row: sum(wr u - wi v); imaginary row: sum(wi u + wr v)
        rows += [2 * tri, 2 * tri, 2 * tri + 1, 2 * tri + 1]
        cols += [t[:, j], n + t[:, j], t[:, j], n + t[:, j]]
        vals += [wr, -wi, wi, wr]
    m = coo_matrix((np.concatenate(vals), (np.concatenate(rows), np.concatenate(cols))),
                   shape=(2 * len(t), 2 * n)).tocsc()
    sample = rim[np.linspace(0, len(rim) - 1, min(len(rim), 64)).astype(int)]
    d = np.linalg.norm(v[sample][:, None] - v[sample][None], axis=2)
    i, j = np.unravel_index(int(np.argmax(d)), d.shape)
    pins = np.array([sample[i], sample[j]])
    pinned_uv = np.array([[0.0, 0.0], [float(d[i, j]), 0.0]])
    fixed = np.r_[pins, n + pins]
    fixed_val = np.r_[pinned_uv[:, 0], pinned_uv[:, 1]]
    free = np.setdiff1d(np.arange(2 * n), fixed)
    unused = np.setdiff1d(np.arange(n), np.unique(t))
    if len(unused):
        raise FractureError(f"the pane's mesh has {len(unused)} vertices used by no triangle")
    a_free, a_fixed = m[:, free], m[:, fixed]
    rhs = -(a_fixed @ fixed_val)
    x = spsolve((a_free.T @ a_free).tocsc(), a_free.T @ rhs)
    out = np.empty(2 * n)
    out[free], out[fixed] = x, fixed_val
    return np.stack([out[:n], out[n:]], axis=1)


def _tutte(surface: Surface, rim: np.ndarray) -> np.ndarray:
    """Tutte's embedding with mean-value weights, the rim on a circle by arc length (cannot fold)."""
    v, t = surface.vertices, surface.triangles
    n = len(v)
    rows, cols, vals = [], [], []
    for k in range(3):
        i, j, m = t[:, k], t[:, (k + 1) % 3], t[:, (k + 2) % 3]
        a, b = v[j] - v[i], v[m] - v[i]
        la, lb = np.linalg.norm(a, axis=1), np.linalg.norm(b, axis=1)
        angle = np.arccos(np.clip(np.einsum("ij,ij->i", a, b) / (la * lb), -1.0, 1.0))
        half = np.tan(0.5 * angle)
        rows += [i, i]
        cols += [j, m]
        vals += [half / la, half / lb]
    w = coo_matrix((np.concatenate(vals), (np.concatenate(rows), np.concatenate(cols))), shape=(n, n)).tocsr()
    lap = (coo_matrix((np.asarray(w.sum(axis=1)).ravel(), (np.arange(n), np.arange(n))), shape=(n, n)) - w).tocsr()
    seg = np.linalg.norm(v[np.roll(rim, -1)] - v[rim], axis=1)
    phi = 2.0 * math.pi * np.r_[0.0, np.cumsum(seg)[:-1]] / seg.sum()
    radius = seg.sum() / (2.0 * math.pi)
    uv = np.zeros((n, 2))
    uv[rim] = radius * np.stack([np.cos(phi), np.sin(phi)], axis=1)
    inner = np.setdiff1d(np.arange(n), rim)
    a = lap[inner][:, inner].tocsc()
    rhs = -(lap[inner][:, rim] @ uv[rim])
    uv[inner, 0] = spsolve(a, rhs[:, 0])
    uv[inner, 1] = spsolve(a, rhs[:, 1])
    return uv
