"""Where a closed thin solid is exactly its mid-surface grown by half the thickness each way. SI units (m).

A thin solid made as a surface with a thickness (every vertex of its outer face has a partner on the inner
face, about one thickness ``h`` away, and the inner face's triangles are the outer's, reversed) has an exact
mid-surface: the midpoints of the pairs, with the pair's own vector over ``h`` as normal field (a unit normal
to within the pairs' spread in distance). Then ``P +- h/2 N`` are the pair's two vertices themselves (to
rounding), so over a mid-surface triangle whose outer and inner triangles are both in the solid the glass
is exactly ``P + t N`` for ``|t| <= h/2`` with P and N blended in the triangle: the curved prism of
:mod:`.solid`, whose caps are the solid's own two triangles. That holds for pairs whose distance is not
exactly ``h``, such as a solid stored in float32 (every STL file, a mesh in the message): it is accepted
where the pairs' distances are within :data:`SPREAD` of ``h`` (a surface with one thickness, rounded; a
solid whose thickness varies more is cut). Along the rim it is so only where the solid's rim wall over the
edge is one flat quad (two triangles through the four paired vertices, within :data:`EXACT` of a thickness):
a prism's rim wall then lies in its plane.

A face remeshed finer on its own (a remesher's edge splits and inserted vertices, on either face or the rim
wall) leaves the solid what it was: a partner triangle (or rim quad) the solid lacks is still exact where the
solid's own triangles in its plane fill it (:func:`_filled`); the prism's cap there is the partner triangle, which
those triangles cover. Such a solid whose outer face is the finer one is paired from its inner face's vertices
(:func:`pair_solid`). Faces remeshed independently (the two tessellations of different polyhedra, as in a CAD
export) have no partner triangles to fill: they are cut.

The cut (:mod:`.cut`) uses the prisms there and cuts only the other shards with manifold3d: the prisms are
what manifold3d cuts from such a solid (tests prove it), found without its booleans.
"""

from __future__ import annotations

import dataclasses

import numpy as np
from scipy.spatial import cKDTree

from glass_fracture_api.enums import FaceKind

#: Rim wall quads whose fourth corner is off the plane of the other three by more than this share of a
#: thickness are not flat; an inserted vertex off its triangle's blend by more is not in it.
EXACT = 1e-9
#: Pairs whose distance differs from the thickness by more than this share of it are not a surface with one
#: thickness (float32 rounds a 6 mm pair at 1 m from the origin by about 2e-5 of it).
SPREAD = 1e-3
#: The two diagonals of a quad split differently on the two faces cross at a pair within this share of the
#: thickness of it (they are apart by the thickness and the quad's bend); a quad bent more is cut (one bent
#: by half a thickness took a crossing whose cells folded: its shards had 1e-8 more face than the solid).
CROSSING = 0.1


@dataclasses.dataclass
class Offset:
    """The part of a solid that is its mid-surface's offset: mid-surface vertices (V, 3) m and normals
    (V, 3) that make it (pair vectors over the thickness), the thickness (m), and its mid-surface triangles
    (K, 3), each triple sorted."""

    vertices: np.ndarray
    normals: np.ndarray
    thickness: float
    triangles: np.ndarray

    def exact(self, vertices: np.ndarray, normals: np.ndarray, triangles: np.ndarray, thickness: float) -> np.ndarray:
        """(T,) bool: the triangles of a mid-surface (whose first vertices are this one's) over which the solid
        is exactly the prism of ``thickness``; all False if the surface, its normals or the thickness differ."""
        n = len(self.vertices)
        out = np.zeros(len(triangles), bool)
        if (thickness != self.thickness or len(vertices) < n or not np.array_equal(vertices[:n], self.vertices)
                or not np.array_equal(normals[:n], self.normals) or len(self.triangles) == 0):
            return out
        # copies of its own vertices (a chart cut open along a seam, :func:`.flatten.seamed`) count as those
        same = np.arange(len(vertices))
        if len(vertices) > n:
            rows = np.ascontiguousarray(np.hstack([vertices, normals]))
            own = {rows[i].tobytes(): i for i in range(n)}
            for i in range(n, len(vertices)):
                same[i] = own.get(rows[i].tobytes(), i)
        t = np.sort(same[np.asarray(triangles, np.int64)], axis=1)
        known = np.all(t < n, axis=1)
        keys = _keys(self.triangles, n)
        out[known] = np.isin(_keys(t[known], n), keys)
        # a triangle with a vertex inserted since (the impact): exact if it lies in an exact triangle of the
        # others' whose point and normal blends the new vertex is
        for f in np.nonzero(~known & (np.sum(t >= n, axis=1) == 1))[0].tolist():
            s = int(t[f, 2])
            ring = np.unique(t[np.any(t == s, axis=1)])
            ring = ring[ring < n]
            for z in ring[~np.isin(ring, t[f])].tolist():
                parent = np.sort(np.r_[t[f, :2], z])
                if not np.isin(_keys(parent[None], n), keys)[0]:
                    continue
                w = _blend(vertices[parent], vertices[s])
                if (w.min() >= -EXACT and np.linalg.norm(w @ vertices[parent] - vertices[s]) <= EXACT * thickness
                        and np.linalg.norm(w @ normals[parent] - normals[s]) <= EXACT):
                    out[f] = True
                    break
        return out


def _blend(corners: np.ndarray, point: np.ndarray) -> np.ndarray:
    """Barycentric weights (3,) of the point of a triangle (3, 3) nearest ``point``'s projection on its plane."""
    a, b, c = corners
    m = np.stack([b - a, c - a], axis=1)
    (l1, l2), *_ = np.linalg.lstsq(m, point - a, rcond=None)
    return np.array([1.0 - l1 - l2, l1, l2])


def _keys(triples: np.ndarray, n: int) -> np.ndarray:
    return (triples[:, 0] * n + triples[:, 1]) * n + triples[:, 2]


def pair_solid(v: np.ndarray, t: np.ndarray, kinds: np.ndarray, outer: np.ndarray, inner: np.ndarray,
               thickness: float):
    """:func:`pair_faces` from the outer face's vertices, and where that leaves some of it inexact from the inner
    face's (a solid whose outer face is the one remeshed finer), turned so that the normals point outwards; the
    one whose exact triangles cover more of the mid-surface, or None if neither pairs."""
    from .surface import Surface                # surface.py builds on this module

    best, best_share = None, -1.0
    for mine, theirs, turn in ((outer, inner, False), (inner, outer, True)):
        tris = t[mine]
        used = np.unique(tris)
        remap = np.full(len(v), -1, np.int64)
        remap[used] = np.arange(len(used))
        face_t = remap[tris]
        got = pair_faces(v, t, kinds, mine, theirs, used, face_t, Surface(v[used], face_t).normals(), thickness)
        if got is None:
            continue
        mid, normals, h, mid_t, offset = got
        if turn:
            normals, mid_t = -normals, mid_t[:, ::-1]
            offset = Offset(mid, normals, h, offset.triangles)
        area = Surface(mid, mid_t).area()
        share = Surface(mid, offset.triangles).area() / area if len(offset.triangles) else 0.0
        if share > best_share:
            best, best_share = (mid, normals, h, mid_t, offset), share
        if share == 1.0:
            break
    return best


def pair_faces(v: np.ndarray, t: np.ndarray, kinds: np.ndarray, outer: np.ndarray, inner: np.ndarray,
               used: np.ndarray, face_t: np.ndarray, face_n: np.ndarray, thickness: float):
    """The mid-surface of a thin solid whose faces pair vertex to vertex, and where it is exact (module doc).

    ``v``, ``t``, ``kinds``: the solid; ``outer`` / ``inner`` (T,) masks of its two faces' triangles;
    ``used`` the solid's vertex id of each outer-face vertex, ``face_t`` the outer face's triangles in those
    ids, ``face_n`` its unit vertex normals, ``thickness`` the measured one. Returns (mid vertices, normals,
    thickness, mid triangles, :class:`Offset`), or None if under half the outer face's vertices pair (then the
    caller keeps its own mid-surface). Unpaired vertices lie half the thickness in from the outer face, along
    its normals; a paired one's normal is its pair's vector over the thickness (module doc). A quad whose two
    faces are split along different diagonals (:func:`_flipped_quads`) becomes four mid triangles about a new
    vertex, exact too; the mid triangles are the outer face's otherwise.
    """
    o = v[used]
    if not inner.any():
        return None
    inner_ids = np.unique(t[inner])
    _d, near = cKDTree(v[inner_ids]).query(o - thickness * face_n)
    partner = inner_ids[near]                                       # solid id of each outer vertex's partner
    n_solid = np.int64(len(v))
    inner_keys = _keys(np.sort(t[inner], axis=1), n_solid)
    paired_tri = np.isin(_keys(np.sort(partner[face_t], axis=1), n_solid), inner_keys)
    paired_tri |= _refined(v, t[inner], partner[face_t], paired_tri, thickness)
    quads, quad_tris = _flipped_quads(face_t, ~paired_tri, partner, inner_keys, n_solid)
    paired = np.zeros(len(o), bool)
    paired[face_t[paired_tri].ravel()] = True
    paired[quads.ravel()] = True
    if paired.mean() < 0.5:
        return None
    gap = o - v[partner]
    d = np.linalg.norm(gap, axis=1)
    h = float(np.median(d[paired]))
    if not 0.0 < h <= 1.0:
        return None
    normals = face_n.copy()
    normals[paired] = gap[paired] / h
    mid = o - 0.5 * h * face_n
    mid[paired] = 0.5 * (o[paired] + v[partner[paired]])
    exact_v = paired & (np.abs(d - h) <= SPREAD * h)
    exact = paired_tri & np.all(exact_v[face_t], axis=1)
    if len(quads):
        # the crossing of the quad's two diagonals (q-p on the outer face, r-s on the inner), on each of them
        q, r, p, s = quads.T
        a, u = mid[p] - mid[q], mid[s] - mid[r]
        w = mid[q] - mid[r]
        aa, au, uu = (np.einsum("ij,ij->i", x, y) for x, y in ((a, a), (a, u), (u, u)))
        aw, uw = np.einsum("ij,ij->i", a, w), np.einsum("ij,ij->i", u, w)
        den = np.maximum(aa * uu - au * au, 1e-300)
        along_outer, along_inner = (au * uw - uu * aw) / den, (aa * uw - au * aw) / den
        x_outer = o[q] + along_outer[:, None] * (o[p] - o[q])
        x_inner = v[partner[r]] + along_inner[:, None] * (v[partner[s]] - v[partner[r]])
        x_gap = x_outer - x_inner
        x_d = np.linalg.norm(x_gap, axis=1)
        ok = ((np.minimum(along_outer, along_inner) > 0.05) & (np.maximum(along_outer, along_inner) < 0.95)
              & (np.abs(x_d - h) <= CROSSING * h) & np.all(exact_v[quads], axis=1))
        # and the four triangles about the crossing face outwards on both faces (no fold)
        x_n = x_gap / np.maximum(x_d, 1e-300)[:, None]
        inner_v = v[partner[quads]]
        for k in range(4):
            c0, c1 = quads[:, k], quads[:, (k + 1) % 4]
            for face, xs in ((o, x_outer), (None, x_inner)):
                a0 = o[c0] if face is not None else inner_v[:, k]
                a1 = o[c1] if face is not None else inner_v[:, (k + 1) % 4]
                ok &= np.einsum("ij,ij->i", np.cross(a1 - a0, xs - a0), x_n) > 0
        x = len(o) + np.arange(int(ok.sum()))
        q, r, p, s = q[ok], r[ok], p[ok], s[ok]
        mid = np.vstack([mid, 0.5 * (x_outer[ok] + x_inner[ok])])
        normals = np.vstack([normals, x_gap[ok] / h])
        exact_v = np.r_[exact_v, np.ones(len(x), bool)]
        keep = np.ones(len(face_t), bool)
        keep[quad_tris[ok].ravel()] = False
        four = np.concatenate([np.stack(c, axis=1) for c in ((q, r, x), (r, p, x), (p, s, x), (s, q, x))])
        face_t = np.concatenate([face_t[keep], four])
        exact = np.r_[exact[keep], np.ones(len(four), bool)]
        used = np.r_[used, np.full(len(x), -1)]
        partner = np.r_[partner, np.full(len(x), -1)]
    # rim edges: the solid's rim wall over them must be one flat quad through the four paired vertices
    e = np.concatenate([face_t[:, [0, 1]], face_t[:, [1, 2]], face_t[:, [2, 0]]])
    e_tri = np.tile(np.arange(len(face_t)), 3)
    m = np.int64(len(mid))
    fwd, back = e[:, 0] * m + e[:, 1], e[:, 1] * m + e[:, 0]
    rim = ~np.isin(fwd, back)
    if rim.any():
        a, b = e[rim, 0], e[rim, 1]
        oa, ob, ia, ib = used[a], used[b], partner[a], partner[b]
        wall_keys = _keys(np.sort(t[kinds == FaceKind.EDGE], axis=1), n_solid)

        def has(*corners):
            return np.isin(_keys(np.sort(np.stack(corners, axis=1), axis=1), n_solid), wall_keys)

        covered = (has(oa, ob, ib) & has(oa, ib, ia)) | (has(oa, ob, ia) & has(ob, ib, ia))
        # or a rim wall remeshed finer: its triangles in the quad's plane fill it
        loose = ~covered & exact_v[a] & exact_v[b]
        if loose.any():
            walls = t[kinds == FaceKind.EDGE]
            quads = np.stack([v[ia[loose]], v[ib[loose]], v[ob[loose]], v[oa[loose]]], axis=1)
            covered[loose] = _filled(quads, v[walls], h)
        p0, p1, p2, p3 = v[ia], v[ib], v[ob], v[oa]
        normal = np.cross(p1 - p0, p3 - p0)
        off = np.abs(np.einsum("ij,ij->i", p2 - p0, normal)) / np.maximum(np.linalg.norm(normal, axis=1), 1e-300)
        flat = covered & (off <= EXACT * h) & exact_v[a] & exact_v[b]
        exact[e_tri[rim][~flat]] = False
    return mid, normals, h, face_t, Offset(mid, normals, h, np.sort(face_t[exact], axis=1))


def _refined(v: np.ndarray, inner_t: np.ndarray, partner_t: np.ndarray, paired_tri: np.ndarray,
             thickness: float) -> np.ndarray:
    """(K,) bool: the outer triangles whose partner triangle (``partner_t`` (K, 3) solid ids, not itself an inner
    triangle) the inner face covers with triangles of its own, split finer (a remeshed inner face: an edge split,
    a vertex inserted; its vertices on the partner triangle's plane within :data:`EXACT` of a thickness).

    Every inner triangle that is no partner triangle is given to the partner triangle that holds its three
    corners (in its plane, inside it); a partner triangle is covered when the areas given to it add up to its
    own within :data:`EXACT` (the inner face's triangles do not overlap: they then fill it). The glass over it
    is then exactly its prism (module doc): its bottom cap lies in the partner triangle, on the inner face.
    """
    out = np.zeros(len(partner_t), bool)
    todo = np.nonzero(~paired_tri)[0]
    if len(todo) == 0 or len(inner_t) == 0:
        return out
    n = np.int64(len(v))
    own = np.isin(_keys(np.sort(inner_t, axis=1), n), _keys(np.sort(partner_t[paired_tri], axis=1), n))
    out[todo] = _filled(v[partner_t[todo]], v[inner_t[~own]], thickness)
    return out


def _filled(polygons: np.ndarray, pieces: np.ndarray, thickness: float) -> np.ndarray:
    """(K,) bool: which flat convex ``polygons`` (K, n, 3), corners in order, triangles ``pieces`` (L, 3, 3) fill.

    Each piece goes to a polygon that holds its three corners (in its plane and inside it, within :data:`EXACT` of
    ``thickness`` m); a polygon is filled when at least two pieces are given to it and their areas add up to its
    own within :data:`EXACT` (pieces of a closed oriented mesh do not overlap: they then cover it).
    """
    k_count = len(polygons)
    if k_count == 0 or len(pieces) == 0:
        return np.zeros(k_count, bool)
    n_corners = polygons.shape[1]
    a = polygons[:, 0]
    fan = [np.cross(polygons[:, i] - a, polygons[:, i + 1] - a) for i in range(1, n_corners - 1)]
    normal = np.sum(fan, axis=0)
    double_area = np.sum([np.linalg.norm(f, axis=1) for f in fan], axis=0)
    unit = normal / np.maximum(np.linalg.norm(normal, axis=1), 1e-300)[:, None]
    k = min(8, k_count)
    _d, near = cKDTree(polygons.mean(axis=1)).query(pieces.mean(axis=1), k=k)
    near = near.reshape(len(pieces), k)
    owner = np.full(len(pieces), -1, np.int64)
    for j in range(k):
        free = np.nonzero(owner < 0)[0]
        if len(free) == 0:
            break
        cand, mine = near[free, j], pieces[free]
        rel = mine - a[cand][:, None]
        inside = np.all(np.abs(np.einsum("lkj,lj->lk", rel, unit[cand])) <= EXACT * thickness, axis=1)
        for i in range(n_corners):
            p0, p1 = polygons[cand, i], polygons[cand, (i + 1) % n_corners]
            side = np.einsum("lkj,lj->lk", np.cross((p1 - p0)[:, None], mine - p0[:, None]), unit[cand])
            inside &= np.all(side >= -EXACT * thickness * np.linalg.norm(p1 - p0, axis=1)[:, None], axis=1)
        owner[free[inside]] = cand[inside]
    got = owner >= 0
    area = np.linalg.norm(np.cross(pieces[got, 1] - pieces[got, 0], pieces[got, 2] - pieces[got, 0]), axis=1)
    covered = np.bincount(owner[got], weights=area, minlength=k_count)
    count = np.bincount(owner[got], minlength=k_count)
    return (count >= 2) & (np.abs(covered - double_area) <= EXACT * double_area)


def _flipped_quads(face_t: np.ndarray, unpaired: np.ndarray, partner: np.ndarray, inner_keys: np.ndarray,
                   n_solid: np.int64) -> tuple[np.ndarray, np.ndarray]:
    """Quads whose outer face is split along one diagonal and whose inner face along the other.

    Two outer triangles (p, q, r) and (q, p, s) that pair with no inner triangle, sharing the edge p-q, make
    the quad (q, r, p, s) counter-clockwise; it is flipped if the inner face has the triangles over (q, r, s)
    and (r, p, s) (their partners). Returns the quads (Q, 4) as (q, r, p, s) and their two triangles (Q, 2),
    each triangle in one quad at most.
    """
    ids = np.nonzero(unpaired)[0]
    if len(ids) < 2:
        return np.zeros((0, 4), np.int64), np.zeros((0, 2), np.int64)
    tri = face_t[ids]
    m = np.int64(face_t.max() + 1)
    e = np.concatenate([tri[:, [0, 1]], tri[:, [1, 2]], tri[:, [2, 0]]])
    opposite = np.concatenate([tri[:, 2], tri[:, 0], tri[:, 1]])
    owner = np.tile(ids, 3)
    fwd = e[:, 0] * m + e[:, 1]
    order = np.argsort(fwd)
    at = np.searchsorted(fwd[order], e[:, 1] * m + e[:, 0])
    at = np.minimum(at, len(order) - 1)
    twin = order[at]
    found = (fwd[twin] == e[:, 1] * m + e[:, 0]) & (e[:, 0] < e[:, 1])       # each shared edge once
    i, j = np.nonzero(found)[0], twin[found]
    p, q, r, s = e[i, 0], e[i, 1], opposite[i], opposite[j]

    def inner_has(x, y, z):
        return np.isin(_keys(np.sort(partner[np.stack([x, y, z], axis=1)], axis=1), n_solid), inner_keys)

    flipped = inner_has(q, r, s) & inner_has(r, p, s)
    i, j, p, q, r, s = i[flipped], j[flipped], p[flipped], q[flipped], r[flipped], s[flipped]
    pair = np.stack([owner[i], owner[j]], axis=1)
    count = np.bincount(pair.ravel(), minlength=len(face_t))
    alone = np.all(count[pair] == 1, axis=1)                      # a triangle in two candidate quads: neither
    return np.stack([q, r, p, s], axis=1)[alone], pair[alone]
