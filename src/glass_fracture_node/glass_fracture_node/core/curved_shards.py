"""Chart cells to shard solids on a curved pane: overlay, lift, caps, the glass past the chart, the cut. SI units.

Each face (a polygon in a chart of the mid-surface) is overlaid with the chart triangles, so every cap piece
lies in one mesh triangle, where the map back to the surface is affine: the shard caps lie exactly on the
glass's two faces. The faces are first made conforming (no corner of one on another's edge); a face inside one
triangle is its own piece, a convex face is clipped against its triangles in numpy (:mod:`.clip`), and the
others' outlines are noded with the triangle edges in numpy and the graph's faces walked (:mod:`.planar`), with
GEOS as the fallback. Side tests and crossings are computed canonically, so neighbours share their vertices
exactly. Each face becomes a curved prism (:mod:`.solid`, cut by :mod:`.cut`): caps at +-h/2 along the
interpolated normal, walls through the thickness. The surface beyond the chart (past the cut locus) is one
shard per connected piece, its cap sewn to the chart's shards along their common edge.
"""

from __future__ import annotations

import mapbox_earcut
import numpy as np
import shapely

from . import clip, planar, seam
from .caps import cap_triangles, ccw, unique_rows
from .chart import Chart, _component, _triangle_adjacency
from .cut import shards as cut_shards
from .errors import FractureError
from .solid import build
from .surface import PaneSolid, Surface


def pane_volume(surface: Surface, normals: np.ndarray, thickness: float) -> float:
    """Volume (m^3) of the whole pane solid: both faces and the rim wall."""
    owner = np.zeros(len(surface.triangles), np.int64)
    shards = build(surface.vertices, normals, thickness, surface.triangles, owner, 1,
                   lambda a, b: np.ones(len(a), bool), 1.0)
    return float(shards.volume[0])


def shards_on_surface(layout: Chart, faces: np.ndarray, thickness: float, density: float,
                      solid: PaneSolid | None = None, join_seam: bool = False, groups: np.ndarray | None = None,
                      return_faces: bool = False):
    """The curved prisms of chart ``faces`` (oriented polygons in uv, m), plus the surface beyond the chart.

    On a chart cut open along a seam (:func:`.flatten.seamed`) the two sides are sewn vertex for vertex
    (:func:`.seam.sew`); ``join_seam``: the faces either side of it are one shard where they meet
    (:func:`.seam.join`; for cracks carried across it; with ``groups`` (n,), only faces of one group: the two
    sides of one cell), else the seam is a crack (the shards follow the faces). ``return_faces``: also return
    the shard of each face (shards past the chart follow the faces').
    """
    # -- overlay: a face in the interior of one chart triangle (a chip, most diced cells) is its own piece; a
    # convex face inside the chart is clipped against its triangles in numpy (:mod:`.clip`); the others'
    # outlines are noded with the chart triangles' edges and polygonized into pieces
    faces = conform(faces, layout.polygon, _tol(layout))
    alone, alone_tri, fast_xy, fast_count, fast_face, fast_tri, index = _fast_pieces(layout, faces)
    geos = ~alone
    geos[fast_face] = False
    pieces, piece_face, piece_tri, walked = _noded_pieces(layout, faces, geos, *index)
    fast_xy, fast_count, fast_face, fast_tri = (np.concatenate([w, f]) for w, f in
                                                zip(walked, (fast_xy, fast_count, fast_face, fast_tri)))
    whole = np.nonzero(alone)[0]
    pieces = np.concatenate([pieces, faces[whole]])
    piece_face = np.concatenate([piece_face, whole, fast_face])
    piece_tri = np.concatenate([piece_tri, alone_tri[whole], fast_tri])
    # -- piece rings, packed (the clipped pieces' one ring each last): global vertices by exact chart coordinates
    rings, ring_piece = shapely.get_rings(pieces, return_index=True)
    xy, ring_of = shapely.get_coordinates(rings, return_index=True)
    last = np.r_[ring_of[1:] != ring_of[:-1], True][:len(ring_of)]
    n_rings = len(rings) + len(fast_count)
    xy = np.concatenate([xy[~last], fast_xy])
    ring_of = np.concatenate([ring_of[~last], np.repeat(np.arange(len(rings), n_rings), fast_count)])
    ring_piece = np.concatenate([ring_piece, len(pieces) + np.arange(len(fast_count))])
    n_pieces = len(pieces) + len(fast_count)
    uniq, gid, _count = unique_rows(xy)
    vertex_tri = np.empty(len(uniq), np.int64)
    vertex_tri[gid] = piece_tri[ring_piece[ring_of]]
    points, normals = layout.lift(uniq, vertex_tri)
    # -- cap triangles: a fan for every convex one-ring piece (most of them), earcut for the rest
    ring_counts = np.bincount(ring_of, minlength=n_rings)
    ring_end = np.cumsum(ring_counts)
    piece_ring_bounds = np.searchsorted(ring_piece, np.arange(n_pieces + 1))
    xy_c = np.ascontiguousarray(xy)
    local, tri_piece = cap_triangles(xy_c, ring_counts, ring_end, piece_ring_bounds)
    # a fan or an earcut call winds all its triangles alike: the sign of a piece's summed area is robust where a
    # near-degenerate triangle's own sign is not
    a, b, c = xy_c[local[:, 0]], xy_c[local[:, 1]], xy_c[local[:, 2]]
    signed = (b[:, 0] - a[:, 0]) * (c[:, 1] - a[:, 1]) - (b[:, 1] - a[:, 1]) * (c[:, 0] - a[:, 0])
    flip = (np.bincount(tri_piece, weights=signed, minlength=n_pieces) < 0)[tri_piece]
    local[flip] = local[flip][:, ::-1]
    cap = gid[local]
    owner = piece_face[tri_piece]
    cap_tri = piece_tri[tri_piece]                      # the mesh triangle each cap triangle lies in
    n_faces = len(faces)
    shard_of = np.arange(n_faces)
    # -- the surface beyond the chart: one shard per connected piece, sewn along the chart's edge
    n_chart_vertices = len(uniq)
    rim_xy = _rim_lines(layout)
    g_points, g_normals, extra_shards, rim_beyond = points, normals, 0, None
    if not layout.inside.all():
        cap_out, owner_out, g_points, g_normals, extra_shards, rim_beyond, tri_out = _beyond(layout, uniq, points,
                                                                                            normals, n_faces)
        cap = np.concatenate([cap, cap_out])
        owner = np.concatenate([owner, owner_out])
        cap_tri = np.concatenate([cap_tri, tri_out])
    merged = None
    if layout.seam is not None:                         # a chart cut open along a seam: its two sides sewn
        seam_3d = layout.surface.vertices[layout.seam]
        cap, owner, merged, cap_tri = seam.sew(cap, owner, g_points, seam_3d, (cap_tri,))
        rim_3d = layout.surface.vertices[_rim_edges(layout)]
        if join_seam or groups is not None:
            every = n_faces + extra_shards
            full = None if groups is None else np.r_[groups, np.max(groups, initial=-1) + 1 + np.arange(extra_shards)]
            owner, n_faces, keep, shard_of = seam.join(cap, owner, g_points, seam_3d, every, full)
            cap, owner, cap_tri, extra_shards = cap[keep], owner[keep], cap_tri[keep], 0
    tol = _tol(layout)

    def rim_edge(a: np.ndarray, b: np.ndarray) -> np.ndarray:
        out = np.zeros(len(a), bool)
        # a wall walked both ways (by the shards on its two sides) is a crack: only the others can be rim
        n_all = np.int64(len(g_points))
        shared = np.isin(a * n_all + b, b * n_all + a)
        chart_edge = (a < n_chart_vertices) & (b < n_chart_vertices) & ~shared
        if merged is not None:                          # a sewn point's neighbours: told in 3-D
            sewn = chart_edge & (merged[a] | merged[b])
            chart_edge &= ~sewn
            mid = 0.5 * (g_points[a[sewn]] + g_points[b[sewn]])
            out[sewn] = seam.on_segments(mid, rim_3d, seam.tolerance(g_points))
        if rim_xy is not None and chart_edge.any():
            mid = 0.5 * (uniq[a[chart_edge]] + uniq[b[chart_edge]])
            out[chart_edge] = shapely.dwithin(rim_xy, shapely.points(mid), tol)
        if rim_beyond is not None:
            other = ~chart_edge & ~shared
            out[other] = rim_beyond(a[other], b[other])
        return out

    exact = None                                        # cap triangles where the solid is exactly the prism
    if solid is not None and solid.offset is not None:
        surface = layout.surface
        exact = solid.offset.exact(surface.vertices, layout.normals, surface.triangles, thickness)[cap_tri]
    shards = cut_shards(g_points, g_normals, thickness, cap, owner, n_faces + extra_shards, rim_edge, density, solid,
                        exact)
    return (shards, shard_of[:len(faces)]) if return_faces else shards


def conform(faces: np.ndarray, outline: shapely.Polygon, tol: float) -> np.ndarray:
    """``faces`` (a tiling of ``outline``) with every corner that lies on another face's edge (a T-junction, within
    ``tol`` m) inserted into that edge: then neighbours share every vertex along their common walls, and the
    walls (twisted quads through the thickness) of the two sides coincide.

    A segment that one face uses and no other, off the outline, ends in a T-junction: only those faces and
    corners are looked at.
    """
    rings, ring_face = shapely.get_rings(faces, return_index=True)
    xy, ring_of = shapely.get_coordinates(rings, return_index=True)
    same = ring_of[1:] == ring_of[:-1]
    seg = np.stack([xy[:-1][same], xy[1:][same]], axis=1)                # (S, 2, 2)
    seg_face = ring_face[ring_of[:-1][same]]
    swap = (seg[:, 0, 0] > seg[:, 1, 0]) | ((seg[:, 0, 0] == seg[:, 1, 0]) & (seg[:, 0, 1] > seg[:, 1, 1]))
    seg[swap] = seg[swap][:, ::-1]
    _uniq, inverse, count = unique_rows(seg.reshape(-1, 4))
    once = np.nonzero(count[inverse] == 1)[0]
    if len(once) == 0:
        return faces
    boundary = outline.boundary
    shapely.prepare(boundary)
    once = once[~shapely.dwithin(boundary, shapely.points(0.5 * (seg[once, 0] + seg[once, 1])), tol)]
    if len(once) == 0:
        return faces
    loose = np.unique(seg_face[once])
    out = faces.copy()
    # each loose face snapped to the corners within tol of it (the others are out of reach of the snap)
    corners = seg[once].reshape(-1, 2)
    face, corner = shapely.STRtree(shapely.points(corners)).query(faces[loose], predicate="dwithin", distance=tol)
    order = np.lexsort((corner, face))
    face, corner = face[order], corner[order]
    have, which = np.unique(face, return_inverse=True)
    out[loose[have]] = shapely.snap(faces[loose[have]], shapely.multipoints(corners[corner], indices=which), tol)
    return out


def _fast_pieces(layout: Chart, faces: np.ndarray):
    """The faces that need no GEOS noding, and their pieces: (alone (n,) bool, alone's triangle (n,), clipped
    pieces' xy (M, 2) packed open rings, their vertex counts, faces and chart triangles).

    A face in the interior of one chart triangle (no point on its edges) is its own piece: noding its outline
    with the triangle edges changes nothing, nor does noding its neighbours' (their common edges lie inside the
    triangle, and no corner of it lies on them). A convex face in the chart's interior is clipped against the
    chart triangles its box meets (:mod:`.clip`).
    """
    ids = np.nonzero(layout.inside)[0]
    corners = layout.uv[layout.surface.triangles[ids]]                  # counter-clockwise (unfolded chart)
    triangles = shapely.polygons(corners)
    tree = shapely.STRtree(triangles)
    f_idx, t_idx = tree.query(faces, predicate="within")
    ok = shapely.contains_properly(triangles[t_idx], faces[f_idx])
    alone = np.zeros(len(faces), bool)
    tri = np.full(len(faces), -1, np.int64)
    alone[f_idx[ok]] = True
    tri[f_idx[ok]] = ids[t_idx[ok]]
    nothing = np.zeros((0, 2)), np.zeros(0, np.int64), np.zeros(0, np.int64), np.zeros(0, np.int64)
    sub = np.nonzero(~alone)[0]
    if len(sub):
        shapely.prepare(layout.polygon)
        holes = shapely.get_num_interior_rings(faces[sub]) > 0
        sub = sub[shapely.contains_properly(layout.polygon, faces[sub]) & ~holes]
    if len(sub) == 0:
        return alone, tri, *nothing, (tree, ids)
    xy, ring_of = shapely.get_coordinates(shapely.get_exterior_ring(faces[sub]), return_index=True)
    last = np.r_[ring_of[1:] != ring_of[:-1], True]
    xy, ring_of = xy[~last], ring_of[~last]
    start, count = clip.packed_rings(xy, ring_of, len(sub))
    convex, order = clip.convex_ccw(xy, start, count)
    convex_ids = np.nonzero(convex)[0]
    if len(convex_ids) == 0:
        return alone, tri, *nothing, (tree, ids)
    pf, pt = tree.query(faces[sub[convex_ids]])
    pair_face = convex_ids[pf]
    order_pairs = np.lexsort((pt, pair_face))
    pair_face, pt = pair_face[order_pairs], pt[order_pairs]
    pxy, pcount, ppair, _ok = clip.clip(xy[order], start, count, corners, pair_face, pt, shapely.area(faces[sub]))
    return alone, tri, pxy, pcount, sub[pair_face[ppair]], ids[pt[ppair]], (tree, ids)


def _noded_pieces(layout: Chart, faces: np.ndarray, mask: np.ndarray, tree: shapely.STRtree, ids: np.ndarray):
    """The pieces of the faces in ``mask``, their faces and chart triangles: the faces' outlines noded with the
    edges of the chart triangles their boxes meet (:func:`.clip.node`) and the graph's faces walked in numpy
    (:mod:`.planar`); GEOS nodes and polygonizes where that graph is not plain (a face segment along a triangle
    edge) or its pieces do not add up to their faces. ``tree``: the chart triangles ``ids`` (mesh triangle of
    each), as polygons.

    Returns (shapely pieces, their faces, their triangles, (xy, vertex counts, faces, triangles) of the pieces
    packed as open rings).
    """
    none = np.zeros(0, np.int64)
    packed = np.zeros((0, 2)), none, none, none
    sel = np.nonzero(mask)[0]
    if len(sel) == 0:
        return np.zeros(0, object), none, none, packed
    near = np.zeros(len(layout.surface.triangles), bool)
    near[ids[tree.query(faces[sel])[1]]] = True
    # face segments with the faces to their left and right (every face's, so both sides are known)
    oriented = shapely.orient_polygons(faces, exterior_cw=False)
    rings, ring_face = shapely.get_rings(oriented, return_index=True)
    xy, ring_of = shapely.get_coordinates(rings, return_index=True)
    same = ring_of[1:] == ring_of[:-1]
    segments, f_left, f_right = _sides(xy[:-1][same], xy[1:][same], ring_face[ring_of[:-1][same]])
    keep = (f_left >= 0) & mask[f_left.clip(0)] | (f_right >= 0) & mask[f_right.clip(0)]
    segments, f_left, f_right = segments[keep], f_left[keep], f_right[keep]
    # the chart triangles' inner edges with the triangles to their left and right
    corners = layout.uv[layout.surface.triangles[ids]]
    edges, t_left, t_right = _sides(corners.reshape(-1, 2), corners[:, [1, 2, 0]].reshape(-1, 2), np.repeat(ids, 3))
    keep = (t_left >= 0) & (t_right >= 0)
    keep[keep] = near[t_left[keep]] | near[t_right[keep]]
    edges, t_left, t_right = edges[keep], t_left[keep], t_right[keep]
    pairs = shapely.STRtree(shapely.linestrings(edges)).query(shapely.linestrings(segments))
    noded = clip.node(segments, edges, pairs)
    if noded is not None:
        sub, parent = noded
        blank_s, blank_e = np.full(len(segments), -1), np.full(len(edges), -1)
        left = np.stack([np.r_[f_left, blank_e], np.r_[blank_s, t_left]], axis=1)[parent]
        right = np.stack([np.r_[f_right, blank_e], np.r_[blank_s, t_right]], axis=1)[parent]
        got = _walked_pieces(layout, faces, mask, tree, ids, planar.faces_of(sub, left, right))
        if got is not None:
            return np.zeros(0, object), none, none, got
        lines = shapely.linestrings(sub)
    else:                                               # a face segment along a triangle edge: GEOS nodes it
        lines = shapely.get_parts(shapely.union_all(shapely.linestrings(np.concatenate([segments, edges]))))
    pieces = shapely.get_parts(shapely.polygonize(lines))
    probe = shapely.point_on_surface(pieces)
    p_idx, f_idx = shapely.STRtree(faces[sel]).query(probe, predicate="within")
    piece_face = np.full(len(pieces), -1, np.int64)
    piece_face[p_idx] = sel[f_idx]
    keep = piece_face >= 0
    pieces, probe, piece_face = pieces[keep], probe[keep], piece_face[keep]
    return pieces, piece_face, _locate(layout, tree, ids, shapely.get_coordinates(probe)), packed


def _walked_pieces(layout: Chart, faces: np.ndarray, mask: np.ndarray, tree: shapely.STRtree, ids: np.ndarray,
                   walked):
    """The graph faces of :func:`.planar.faces_of` that are pieces of the faces in ``mask``, packed, or None if
    they do not add up to those faces (to 1e-9 of each). A graph face whose labels disagree spans faces not in
    ``mask`` (their common segments are not in the graph); it is left out."""
    if walked is None:
        return None
    xy, sizes, lab, area = walked
    first = np.cumsum(sizes) - sizes
    face, tri = lab[:, 0].copy(), lab[:, 1].copy()
    bounded = area > 0.0
    # a whole triangle (no face segment on its walk): its face by its centroid; a face in the interior of a
    # triangle but for a corner on its edge (no triangle edge on its walk): its triangle by a point inside
    loose = np.nonzero(bounded & (face == -1))[0]
    if len(loose):
        centre = np.stack([np.add.reduceat(xy[:, k], first)[loose] for k in range(2)], axis=1) / sizes[loose, None]
        sel = np.nonzero(mask)[0]
        p_idx, f_idx = shapely.STRtree(faces[sel]).query(shapely.points(centre), predicate="within")
        face[loose[p_idx]] = sel[f_idx]
    keep = bounded & (face >= 0)
    keep[keep] = mask[face[keep]]
    lost = np.nonzero(keep & (tri < 0))[0]
    if len(lost):
        ring = np.repeat(np.arange(len(sizes)), sizes)
        take = np.isin(ring, lost)
        polys = shapely.polygons(shapely.linearrings(xy[take], indices=np.searchsorted(lost, ring[take])))
        tri[lost] = _locate(layout, tree, ids, shapely.get_coordinates(shapely.point_on_surface(polys)))
    total = np.bincount(face[keep], weights=area[keep], minlength=len(faces))
    want = shapely.area(faces[mask])
    if np.any(np.abs(total[mask] - want) > clip.AREA_TOL * want):
        return None
    ring = np.repeat(np.arange(len(sizes)), sizes)
    return xy[keep[ring]], sizes[keep], face[keep], tri[keep]


def _sides(a: np.ndarray, b: np.ndarray, owner: np.ndarray):
    """Directed edges a -> b (K, 2) of polygons ``owner`` (K,), each with its polygon on its left: the unique
    segments (S, 2, 2), lexicographically smaller end first, and the polygon to the left and to the right of
    each (-1: none)."""
    swap = (a[:, 0] > b[:, 0]) | ((a[:, 0] == b[:, 0]) & (a[:, 1] > b[:, 1]))
    seg = np.stack([np.where(swap[:, None], b, a), np.where(swap[:, None], a, b)], axis=1)
    uniq, inverse, _ = unique_rows(seg.reshape(-1, 4))
    left = np.full(len(uniq), -1, np.int64)
    right = np.full(len(uniq), -1, np.int64)
    left[inverse[~swap]] = owner[~swap]
    right[inverse[swap]] = owner[swap]
    return uniq.reshape(-1, 2, 2), left, right


def _locate(layout: Chart, tree: shapely.STRtree, ids: np.ndarray, uv: np.ndarray) -> np.ndarray:
    """:meth:`.Chart.locate` with the chart triangles' tree at hand (see :func:`_noded_pieces`)."""
    pts, hit = tree.query(shapely.points(uv), predicate="dwithin", distance=1e-9)
    tri = ids[hit]
    score = layout.barycentric(uv[pts], tri).min(axis=1)
    out = np.full(len(uv), -1, np.int64)
    order = np.argsort(score)                                           # later (better) wins
    out[pts[order]] = tri[order]
    lost = np.nonzero(out < 0)[0]
    if len(lost):
        out[lost] = layout.locate(uv[lost])
    return out


def _tol(layout: Chart) -> float:
    return 1e-9 * max(1.0, float(np.abs(layout.uv).max()))


def _rim_edges(layout: Chart) -> np.ndarray:
    """The mesh's rim edges, but those of a seam the chart was cut open along (glass, not rim)."""
    rim = layout.surface.boundary_edges()
    if layout.seam is not None:
        n = len(layout.surface.vertices)
        rim = rim[~np.isin(rim[:, 0] * n + rim[:, 1], layout.seam[:, 0] * n + layout.seam[:, 1])]
    return rim


def _rim_lines(layout: Chart):
    """The mesh rim inside the chart, as lines in uv (or None)."""
    rim = _rim_edges(layout)
    in_chart = np.zeros(len(layout.surface.vertices), bool)
    in_chart[layout.surface.triangles[layout.inside].ravel()] = True
    rim = rim[in_chart[rim[:, 0]] & in_chart[rim[:, 1]]]
    if len(rim) == 0:
        return None
    lines = shapely.multilinestrings(shapely.linestrings(layout.uv[rim]))
    shapely.prepare(lines)
    return lines


def _beyond(layout: Chart, uniq: np.ndarray, points: np.ndarray, normals: np.ndarray, first_shard: int):
    """Cap triangles of the surface outside the chart, one shard per connected piece.

    Returns (cap, owner, all points, all normals, number of new shards, rim test of an edge (a, b) beyond,
    mesh triangle of each cap triangle).
    Mesh vertices on the chart's edge keep their chart ids; points the chart's faces put on a chart-edge
    mesh edge are inserted into the outside triangle there, so both sides share the same vertices.
    """
    surface = layout.surface
    tris = surface.triangles
    outside = ~layout.inside
    adjacency = _triangle_adjacency(tris, len(surface.vertices))
    in_chart_vertex = np.zeros(len(surface.vertices), bool)
    in_chart_vertex[tris[layout.inside].ravel()] = True
    # global ids of mesh vertices: chart vertices by their exact uv, the rest appended
    gid_of = np.full(len(surface.vertices), -1, np.int64)
    chart_vs = np.nonzero(in_chart_vertex)[0]
    pos = _find_rows(uniq, layout.uv[chart_vs])
    gid_of[chart_vs] = pos
    rest = np.nonzero(~in_chart_vertex)[0]
    gid_of[rest] = len(uniq) + np.arange(len(rest))
    all_points = np.vstack([points, surface.vertices[rest]])
    all_normals = np.vstack([normals, layout.normals[rest]])
    # chart-edge mesh edges: edges of outside triangles with both ends in the chart and an inside neighbour
    out_ids = np.nonzero(outside)[0]
    owner_of_tri = np.full(len(tris), -1, np.int64)
    pieces = beyond_pieces(layout, adjacency)
    for k, piece in enumerate(pieces):
        owner_of_tri[piece] = first_shard + k
    n_new = len(pieces)
    chart_xy_tree = shapely.STRtree(shapely.points(uniq))
    caps, owners, cap_tris = [], [], []
    tol = _tol(layout)
    for f in out_ids:
        corner = tris[f]
        ring = []
        for k in range(3):
            a, b = corner[k], corner[(k + 1) % 3]
            ring.append(gid_of[a])
            if in_chart_vertex[a] and in_chart_vertex[b]:
                seg = shapely.linestrings(layout.uv[[a, b]])
                near = chart_xy_tree.query(seg, predicate="dwithin", distance=tol)
                ua, ub = layout.uv[a], layout.uv[b]
                d = ub - ua
                s = ((uniq[near] - ua) @ d) / (d @ d)
                inner = (s > 1e-12) & (s < 1 - 1e-12)
                for q in near[inner][np.argsort(s[inner])]:
                    ring.append(int(q))
        ring = np.array(ring, np.int64)
        if len(ring) == 3:
            caps.append(ring[None, :])
        else:
            # triangulate in the triangle's own plane
            p = all_points[ring]
            e1 = p[1] - p[0]
            e1 /= np.linalg.norm(e1)
            nrm = np.cross(p[1] - p[0], p[-1] - p[0])
            e2 = np.cross(nrm / np.linalg.norm(nrm), e1)
            plane = np.stack([(p - p[0]) @ e1, (p - p[0]) @ e2], axis=1)
            local = mapbox_earcut.triangulate_float64(plane, np.array([len(ring)], np.uint32)).astype(np.int64)
            caps.append(ccw(plane, local.reshape(-1, 3), ring[local].reshape(-1, 3)))
        owners.append(np.full(len(caps[-1]), owner_of_tri[f]))
        cap_tris.append(np.full(len(caps[-1]), f))
    # the mesh rim beyond the chart: edges between two outside-or-chart-edge vertices on a rim mesh edge
    rim = surface.boundary_edges()
    rim_g = np.sort(gid_of[rim], axis=1)
    n_all = len(all_points)
    rim_keys = rim_g[:, 0] * n_all + rim_g[:, 1]

    def rim_test(a: np.ndarray, b: np.ndarray) -> np.ndarray:
        lo, hi = np.minimum(a, b), np.maximum(a, b)
        return np.isin(lo * n_all + hi, rim_keys)

    return (np.concatenate(caps), np.concatenate(owners), all_points, all_normals, n_new, rim_test,
            np.concatenate(cap_tris))


def beyond_pieces(layout: Chart, adjacency=None) -> list[np.ndarray]:
    """The mesh triangles past the chart, one (sorted) index array per connected piece: the shards there, in
    order (each is shard ``len(faces) + k`` of :func:`shards_on_surface`)."""
    tris = layout.surface.triangles
    if adjacency is None:
        adjacency = _triangle_adjacency(tris, len(layout.surface.vertices))
    remaining = ~layout.inside
    pieces = []
    while remaining.any():
        comp = _component(adjacency, remaining, np.nonzero(remaining)[0][:1])
        pieces.append(np.nonzero(comp)[0])
        remaining &= ~comp
    return pieces


def _find_rows(table: np.ndarray, rows: np.ndarray) -> np.ndarray:
    """Index of each of ``rows`` in the lexicographically sorted unique ``table`` (exact match)."""
    view = np.ascontiguousarray(table).view([("x", float), ("y", float)]).ravel()
    keys = np.ascontiguousarray(rows).view([("x", float), ("y", float)]).ravel()
    pos = np.searchsorted(view, keys)
    pos = np.minimum(pos, len(view) - 1)
    if np.any(view[pos] != keys):
        raise FractureError("internal: a chart-edge vertex is missing from the shard vertices")
    return pos
