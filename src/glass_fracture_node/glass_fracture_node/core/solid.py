"""Curved shards as closed solids: cap triangles on the mid-surface offset to +-h/2, walls, mass properties.

A shard is given by its cap triangles, each vertex a *global* vertex id with a mid-surface point P and a
unit normal N. The shard solid is bounded by the top cap (P + h/2 N), the bottom cap (P - h/2 N) and one
wall quad per boundary edge of its cap. Neighbouring shards split a shared wall quad along the same
diagonal (from the bottom of the lower id to the top of the higher id), so their walls coincide and the
shards tile the glass without gaps or overlaps.
"""

from __future__ import annotations

import numpy as np

from glass_fracture_api.enums import FaceKind

from .shards import Shards

SURFACE, CRACK, EDGE = FaceKind.SURFACE, FaceKind.CRACK, FaceKind.EDGE


def boundary_edges(cap: np.ndarray, owner: np.ndarray, n_vertices: int) -> tuple[np.ndarray, np.ndarray]:
    """Directed edges (E, 2) of each shard's cap used once within the shard (its outline), and their owner."""
    edges = np.concatenate([cap[:, [0, 1]], cap[:, [1, 2]], cap[:, [2, 0]]])
    own = np.concatenate([owner, owner, owner]).astype(np.int64)
    g = np.int64(n_vertices)
    lo, hi = np.minimum(edges[:, 0], edges[:, 1]), np.maximum(edges[:, 0], edges[:, 1])
    key = (own * g + lo) * g + hi               # an inner edge is walked once each way: its key comes twice
    order = np.argsort(key)
    ordered = key[order]
    twice = ordered[1:] == ordered[:-1]
    once = np.ones(len(key), bool)
    once[order[1:][twice]] = False
    once[order[:-1][twice]] = False
    return edges[once], own[once]


def split_pinches(cap: np.ndarray, owner: np.ndarray, points: np.ndarray, normals: np.ndarray):
    """Give every fan of cap triangles around a pinch vertex (a shard outline touching itself) its own copy.

    Otherwise the wall edge through that vertex would be used twice in one direction (not a 2-manifold).
    Returns (cap, points, normals, source, outline): the copies appended, ``source`` the original id of every
    point, ``outline`` the :func:`boundary_edges` of the returned cap.
    """
    edges, e_owner = boundary_edges(cap, owner, len(points))
    key = e_owner * len(points) + edges[:, 0]
    uniq, count = np.unique(key, return_counts=True)
    pinches = uniq[count > 1]
    if len(pinches) == 0:
        return cap, points, normals, np.arange(len(points)), (edges, e_owner)
    cap = cap.copy()
    extra = []
    for k in pinches.tolist():
        shard, v = divmod(k, len(points))
        tris = np.nonzero((owner == shard) & np.any(cap == v, axis=1))[0]
        parent = list(range(len(tris)))

        def find(i: int) -> int:
            while parent[i] != i:
                parent[i] = parent[parent[i]]
                i = parent[i]
            return i

        others = [set(cap[t].tolist()) - {v} for t in tris]
        for i in range(len(tris)):
            for j in range(i + 1, len(tris)):
                if others[i] & others[j]:               # they share an edge through v
                    parent[find(i)] = find(j)
        fans: dict[int, list[int]] = {}
        for i in range(len(tris)):
            fans.setdefault(find(i), []).append(int(tris[i]))
        for fan in list(fans.values())[1:]:
            copy = len(points) + len(extra)
            extra.append(v)
            rows = np.array(fan)
            cap[rows] = np.where(cap[rows] == v, copy, cap[rows])
    extra = np.array(extra, np.int64)
    source = np.r_[np.arange(len(points)), extra]
    points, normals = np.vstack([points, points[extra]]), np.vstack([normals, normals[extra]])
    return cap, points, normals, source, boundary_edges(cap, owner, len(points))


def orient_caps(points: np.ndarray, normals: np.ndarray, cap: np.ndarray) -> np.ndarray:
    """Cap triangles wound counter-clockwise seen from the +normal side."""
    a, b, c = points[cap[:, 0]], points[cap[:, 1]], points[cap[:, 2]]
    n = normals[cap[:, 0]] + normals[cap[:, 1]] + normals[cap[:, 2]]
    flip = np.einsum("ij,ij->i", np.cross(b - a, c - a), n) < 0
    cap = cap.copy()
    cap[flip] = cap[flip][:, ::-1]
    return cap


def build(points: np.ndarray, normals: np.ndarray, thickness: float, cap: np.ndarray, owner: np.ndarray,
          n_shards: int, rim_edge, density: float, orient: bool = True) -> Shards:
    """Closed shard solids from cap triangles (global ids) with ``owner`` shard; ``rim_edge(a, b)`` marks EDGE walls.

    ``orient``: wind each cap triangle by its own normal (else they come counter-clockwise about +normal).

    ``points``/``normals`` (G, 3): mid-surface points (m) and unit normals; ``thickness`` m; density kg/m^3.
    """
    h = float(thickness)
    cap = np.asarray(cap, np.int64)
    if orient:
        cap = orient_caps(points, normals, cap)
    owner = np.asarray(owner, np.int64)
    order = np.argsort(owner, kind="stable")
    cap, owner = cap[order], owner[order]
    cap, points, normals, source, (edges, e_owner) = split_pinches(cap, owner, points, normals)
    g = len(points)
    # -- per-shard vertex tables: each used global id once per shard, bottom copy then top copy
    key = np.unique(owner[:, None] * g + cap).ravel() if len(cap) else np.zeros(0, np.int64)
    key_shard, key_gid = key // g, key % g
    counts = np.bincount(key_shard, minlength=n_shards)
    first = np.r_[0, np.cumsum(counts)[:-1]]

    def local(shard: np.ndarray, gid: np.ndarray) -> np.ndarray:
        return np.searchsorted(key, shard * g + gid) - first[shard]

    v_start = 2 * first
    vertices = np.empty((2 * len(key), 3))
    rank = np.arange(len(key)) - first[key_shard]
    vertices[v_start[key_shard] + rank] = points[key_gid] - 0.5 * h * normals[key_gid]
    vertices[v_start[key_shard] + counts[key_shard] + rank] = points[key_gid] + 0.5 * h * normals[key_gid]
    cap_local = local(owner[:, None], cap)
    top = cap_local + counts[owner][:, None]
    bottom = cap_local[:, ::-1]
    # -- walls along each shard's outline, split along the shared diagonal
    a, b = edges[:, 0], edges[:, 1]
    la, lb = local(e_owner, a), local(e_owner, b)
    up = counts[e_owner]
    low_first = source[a] < source[b]            # the diagonal a neighbour without a pinch copy takes too
    w1 = np.where(low_first[:, None], np.stack([la, lb, lb + up], 1), np.stack([la, lb, la + up], 1))
    w2 = np.where(low_first[:, None], np.stack([la, lb + up, la + up], 1), np.stack([lb, lb + up, la + up], 1))
    wall_kind = np.where(rim_edge(source[a], source[b]), EDGE, CRACK).astype(np.uint8)
    tris = np.concatenate([bottom, top, w1, w2])
    tri_owner = np.concatenate([owner, owner, e_owner, e_owner])
    kinds = np.concatenate([np.full(2 * len(cap), SURFACE, np.uint8), wall_kind, wall_kind])
    order = np.argsort(tri_owner, kind="stable")
    triangles, tri_owner, kinds = tris[order], tri_owner[order], kinds[order]
    tri_counts = np.bincount(tri_owner, minlength=n_shards)
    triangle_offsets = np.r_[0, np.cumsum(tri_counts)[:-1]]
    vertex_owner = np.repeat(np.arange(n_shards), 2 * counts)
    global_tris = triangles + v_start[tri_owner][:, None]
    volume, centroid, inertia = mass_properties(vertices, global_tris, tri_owner, vertex_owner, n_shards, density)
    pa, pb, pc = (points[cap[:, k]] for k in range(3))
    area = np.bincount(owner, weights=0.5 * np.linalg.norm(np.cross(pb - pa, pc - pa), axis=1), minlength=n_shards)
    return Shards(vertices=vertices, vertex_offsets=v_start.astype(np.uint32), triangles=triangles.astype(np.uint32),
                  triangle_offsets=triangle_offsets.astype(np.uint32), face_kinds=kinds, area=area, volume=volume,
                  mass=volume * density, centroid=centroid, inertia=inertia,
                  faces=np.full(n_shards, None, dtype=object))


def mass_properties(vertices: np.ndarray, triangles: np.ndarray, owner: np.ndarray, vertex_owner: np.ndarray,
                    n: int, density: float):
    """Volume (m^3), centroid (m) and inertia about the centroid (kg m^2) of closed oriented triangle meshes.

    Each triangle spans a signed tetrahedron with a reference point of its mesh; summed, they give the
    exact moments of the enclosed uniform solid (Tonon, "Explicit exact formulas for the 3-D tetrahedron
    inertia tensor in terms of its vertex coordinates", J. Math. Stat. 2004).
    """
    counts = np.bincount(vertex_owner, minlength=n)
    ref = np.zeros((n, 3))
    has = counts > 0
    ref[has] = vertices[np.r_[0, np.cumsum(counts)[:-1]][has]]          # first vertex of each mesh
    o = ref[owner]
    a, b, c = (vertices[triangles[:, k]] - o for k in range(3))
    det = np.einsum("ij,ij->i", a, np.cross(b, c))                      # 6 x signed tetra volume

    def total(values: np.ndarray) -> np.ndarray:
        return np.bincount(owner, weights=values, minlength=n)

    volume = total(det) / 6.0
    s = a + b + c
    first = np.stack([total(det * s[:, k]) for k in range(3)], axis=1) / 24.0          # integral of x dV
    safe = np.where(volume != 0, volume, 1.0)
    local_centroid = first / safe[:, None]
    second = np.empty((n, 3, 3))                                                       # integral of x x^T dV
    for i in range(3):
        for j in range(i, 3):
            vv = a[:, i] * a[:, j] + b[:, i] * b[:, j] + c[:, i] * c[:, j] + s[:, i] * s[:, j]
            second[:, i, j] = second[:, j, i] = total(det * vv) / 120.0
    eye = np.eye(3)[None]
    covariance = second - volume[:, None, None] * local_centroid[:, :, None] * local_centroid[:, None, :]
    inertia = density * (np.trace(covariance, axis1=1, axis2=2)[:, None, None] * eye - covariance)
    return volume, ref + local_centroid, inertia


def offset_solid(points: np.ndarray, normals: np.ndarray, triangles: np.ndarray, thickness: float):
    """The closed solid of a mid-surface mesh with a thickness (m): faces at +-h/2 along ``normals``, rim walls.

    The same solid as one shard of :func:`build` (caps SURFACE, rim walls EDGE), as a :class:`.surface.PaneSolid`.
    """
    from .surface import PaneSolid

    one = build(points, normals, thickness, triangles, np.zeros(len(triangles), np.int64), 1,
                lambda a, b: np.ones(len(a), bool), 1.0)
    return PaneSolid(one.vertices, one.triangles.astype(np.int64), one.face_kinds)
