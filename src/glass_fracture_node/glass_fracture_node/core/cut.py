"""Shards cut from the pane's solid with manifold3d: one cutting tool per shard, intersected with the solid.

A tool is the shard's cell on the mid-surface (its cap triangles, global vertex ids with a point P and a
unit normal N) extruded along the normals to ``P + z N`` for ``z`` in [-d, d], d = :data:`REACH` thicknesses:
well beyond both faces. Where the cell meets the pane's rim it gets a skirt: every rim vertex has an outer
copy :data:`SKIRT` thicknesses out along the surface's outward conormal, and every rim edge a quad out to
those copies, so that the tool ends beyond the solid's rim (the solid's own rim faces bound the shard).
Neighbouring tools share the same wall vertices and split each wall quad along the same diagonal, so the
tools tile the space around the glass; the shards ``solid ^ tool`` then tile the solid.

Each wall column also has vertices at ``z = +-h/2``: for a pane given as a surface with a thickness, whose
solid has its faces exactly there, the cut shards are the prisms of :mod:`.solid` (the test proves it). On
any solid they keep the split of a twisted wall quad close to its ruled surface inside the glass: with one
quad per column, the walls of shards meeting at a vertex crossed inside a bottle (measured: 5e-7 of its
volume counted twice, 2e-10 with three quads).
Tools of shards that share no wall are cut together, in one boolean (:func:`cut`).

Face kinds ride on manifold3d's per-triangle face IDs through the booleans: the solid's triangles carry
their own kind (SURFACE on its faces, EDGE on its rim), a tool's walls CRACK, a tool's caps and outer skirt
walls :data:`OUTSIDE` (none of them may survive a cut: they lie outside the glass).
"""

from __future__ import annotations

import numpy as np

from glass_fracture_api.enums import FaceKind

from .errors import FractureError
from .shards import Shards
from .solid import boundary_edges, build, mass_properties, split_pinches
from .surface import PaneSolid

#: Half-height of a tool, in pane thicknesses (the glass's faces are at 0.5).
REACH = 1.5
#: How far (in pane thicknesses) a tool's skirt reaches past the mid-surface's rim.
SKIRT = 2.0
#: Face ID of tool triangles outside the glass (caps, outer skirt walls).
OUTSIDE = 3


def manifold_of(vertices: np.ndarray, triangles: np.ndarray, face_id: np.ndarray, what: str):
    """A manifold3d.Manifold of a closed oriented mesh with per-triangle face IDs, or FractureError."""
    import manifold3d

    mesh = manifold3d.Mesh64(vert_properties=np.array(vertices, np.float64, order="C"),
                             tri_verts=np.array(triangles, np.uint64, order="C"),
                             face_id=np.array(face_id, np.uint64, order="C"))
    solid = manifold3d.Manifold(mesh)
    if solid.status() != manifold3d.Error.NoError:
        raise FractureError(f"{what} is not a closed oriented 2-manifold (manifold3d: {solid.status().name})")
    return solid


def tools(points: np.ndarray, normals: np.ndarray, thickness: float, cap: np.ndarray, owner: np.ndarray,
          n_shards: int, rim_edge):
    """The cutting tools of the shards, packed: (vertices, triangles (global), face IDs, triangle owner, vertex owner,
    neighbours (N, 2): pairs of shards whose tools share a wall).

    ``cap`` (C, 3) global ids wound counter-clockwise about +normal, ``owner`` (C,) its shard; ``points`` /
    ``normals`` (G, 3) mid-surface points (m) and normals; ``rim_edge(a, b)`` marks edges on the pane's rim.
    """
    h = float(thickness)
    cap = np.asarray(cap, np.int64)
    owner = np.asarray(owner, np.int64)
    order = np.argsort(owner, kind="stable")
    cap, owner = cap[order], owner[order]
    cap, points, normals, source, (edges, e_owner) = split_pinches(cap, owner, points, normals)
    # -- skirts: rim edges (a -> b, the cell on their left) get a quad out to the rim vertices' outer copies
    rim = rim_edge(source[edges[:, 0]], source[edges[:, 1]])
    if rim.any():
        a, b = edges[rim, 0], edges[rim, 1]
        out = np.cross(points[b] - points[a], normals[a] + normals[b])
        out /= np.linalg.norm(out, axis=1)[:, None]
        rim_src, inv = np.unique(source[np.r_[a, b]], return_inverse=True)
        push = np.zeros((len(rim_src), 3))
        np.add.at(push, inv, np.r_[out, out])
        push /= np.linalg.norm(push, axis=1)[:, None]
        g = len(points)
        outer = g + inv                                               # outer copy of a, then of b
        oa, ob = outer[:len(a)], outer[len(a):]
        points = np.vstack([points, points[rim_src] + SKIRT * h * push])
        normals = np.vstack([normals, normals[rim_src]])
        source = np.r_[source, g + np.arange(len(rim_src))]           # outer copies are their own source
        skirt = np.concatenate([np.stack([a, oa, ob], 1), np.stack([a, ob, b], 1)])
        skirt_owner = np.r_[e_owner[rim], e_owner[rim]]
        cap = np.concatenate([cap, skirt])
        owner = np.concatenate([owner, skirt_owner])
        order = np.argsort(owner, kind="stable")
        cap, owner = cap[order], owner[order]
        edges, e_owner = boundary_edges(cap, owner, len(points))
        outer_wall = (edges[:, 0] >= g) & (edges[:, 1] >= g)
    else:
        outer_wall = np.zeros(len(edges), bool)
    g = len(points)
    # -- per-shard vertex tables: each used global id once per shard, at four heights
    key = np.unique(owner[:, None] * g + cap).ravel()
    key_shard, key_gid = key // g, key % g
    counts = np.bincount(key_shard, minlength=n_shards)
    first = np.r_[0, np.cumsum(counts)[:-1]]
    rank = np.arange(len(key)) - first[key_shard]
    levels = np.array([-REACH * h, -0.5 * h, 0.5 * h, REACH * h])
    n_levels = len(levels)
    v_start = n_levels * first
    vertices = np.empty((n_levels * len(key), 3))
    for k, z in enumerate(levels):
        vertices[v_start[key_shard] + k * counts[key_shard] + rank] = points[key_gid] + z * normals[key_gid]

    def at(shard: np.ndarray, gid: np.ndarray, level: int) -> np.ndarray:
        return v_start[shard] + level * counts[shard] + np.searchsorted(key, shard * g + gid) - first[shard]

    bottom = at(owner[:, None], cap[:, ::-1], 0)
    top = at(owner[:, None], cap, n_levels - 1)
    # -- walls: three quads up each outline edge, split along the diagonal both neighbours choose
    a, b = edges[:, 0], edges[:, 1]
    low_first = (source[a] < source[b])[:, None]
    walls, wall_owner, wall_id = [], [], []
    kind = np.where(outer_wall, OUTSIDE, FaceKind.CRACK)
    for k in range(n_levels - 1):
        la, lb = at(e_owner, a, k), at(e_owner, b, k)
        ua, ub = at(e_owner, a, k + 1), at(e_owner, b, k + 1)
        walls += [np.where(low_first, np.stack([la, lb, ub], 1), np.stack([la, lb, ua], 1)),
                  np.where(low_first, np.stack([la, ub, ua], 1), np.stack([lb, ub, ua], 1))]
        wall_owner += [e_owner, e_owner]
        wall_id += [kind, kind]
    triangles = np.concatenate([bottom, top] + walls)
    tri_owner = np.concatenate([owner, owner] + wall_owner)
    face_id = np.concatenate([np.full(2 * len(cap), OUTSIDE)] + wall_id)
    order = np.argsort(tri_owner, kind="stable")
    vertex_owner = np.repeat(np.arange(n_shards), n_levels * counts)
    # -- neighbours: the two shards walking one wall edge
    wall_key = np.minimum(source[a], source[b]) * len(source) + np.maximum(source[a], source[b])
    by_key = np.argsort(wall_key, kind="stable")
    same = wall_key[by_key][1:] == wall_key[by_key][:-1]
    pairs = np.stack([e_owner[by_key][:-1][same], e_owner[by_key][1:][same]], axis=1)
    return vertices, triangles[order], face_id[order], tri_owner[order], vertex_owner, pairs[pairs[:, 0] != pairs[:, 1]]


def cut(solid: PaneSolid, points: np.ndarray, normals: np.ndarray, thickness: float, cap: np.ndarray,
        owner: np.ndarray, n_shards: int, rim_edge, density: float) -> Shards:
    """The shards ``solid ^ tool`` of every cell (see :func:`tools`), with mass properties (density kg/m^3).

    The tools are cut in batches of shards no two of which share a wall (a greedy colouring): one boolean
    per batch, whose result falls apart into one connected piece per shard, told apart by the face IDs its
    tool's walls carry (``kind + 4 (shard + 1)``). A shard whose pieces cannot be told apart so (none seen
    in the tests' sweeps but a vertex shared by two tools of a batch) is cut alone.
    """
    return pack(*_cut_pieces(solid, points, normals, thickness, cap, owner, n_shards, rim_edge), density)


def _cut_pieces(solid: PaneSolid, points: np.ndarray, normals: np.ndarray, thickness: float, cap: np.ndarray,
                owner: np.ndarray, n_shards: int, rim_edge) -> tuple[list, list, list, list]:
    """The boolean results of :func:`cut`, as :func:`pack` takes them (shards without caps are left out)."""
    body = solid.manifold()
    vertices, triangles, face_id, tri_owner, vertex_owner, pairs = tools(points, normals, thickness, cap, owner,
                                                                         n_shards, rim_edge)
    colour = _colours(n_shards, pairs)
    colour[np.bincount(tri_owner, minlength=n_shards) == 0] = -1       # no tool: nothing to cut
    tagged = face_id + 4 * (tri_owner + 1)
    got_v, got_t, got_k, got_s = [], [], [], []
    redo = []
    for c in range(int(colour.max()) + 1 if n_shards else 0):
        members = np.nonzero(colour == c)[0]
        if len(members) == 0:
            continue
        tris = np.nonzero(colour[tri_owner] == c)[0]
        verts = np.nonzero(colour[vertex_owner] == c)[0]
        remap = np.full(len(vertices), -1, np.int64)
        remap[verts] = np.arange(len(verts))
        tool = manifold_of(vertices[verts], remap[triangles[tris]], tagged[tris],
                           f"internal: the cutting tools of batch {c}")
        v, t, k, shard, lost = _by_shard((body ^ tool).to_mesh64(), int(members[0]) if len(members) == 1 else None)
        if lost is None:                                    # a piece with no tool's wall: cut each one alone
            redo += members.tolist()
            continue
        got_v.append(v)
        got_t.append(t)
        got_k.append(k)
        got_s.append(shard)
        redo += lost
    for i in redo:
        tris = np.nonzero(tri_owner == i)[0]
        v0 = int(np.searchsorted(vertex_owner, i))
        tool = manifold_of(vertices[vertex_owner == i], triangles[tris] - v0, tagged[tris],
                           f"internal: the cutting tool of shard {i}")
        v, t, k, shard, lost = _by_shard((body ^ tool).to_mesh64(), alone=i)
        got_v.append(v)
        got_t.append(t)
        got_k.append(k)
        got_s.append(shard)
    return got_v, got_t, got_k, got_s


def _colours(n: int, pairs: np.ndarray) -> np.ndarray:
    """A greedy colouring of the shards (most neighbours first): no two neighbours share a colour."""
    neighbours = [[] for _ in range(n)]
    for i, j in pairs.tolist():
        neighbours[i].append(j)
        neighbours[j].append(i)
    colour = np.full(n, -1, np.int64)
    for s in np.argsort([-len(q) for q in neighbours], kind="stable").tolist():
        used = {int(colour[q]) for q in neighbours[s]}
        c = 0
        while c in used:
            c += 1
        colour[s] = c
    return colour


def _by_shard(mesh, alone: int | None = None):
    """A boolean's result split into its shards: (vertices, triangles (global), kinds, shard of each triangle, lost).

    Every connected piece belongs to the shard whose tool walls it carries; ``lost``: shards in a piece
    carrying two tools' walls (then nothing of them is returned), or None if a piece carries none (it
    cannot be told whose it is). ``alone``: the one shard cut.
    """
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import connected_components

    tri = np.asarray(mesh.tri_verts, np.int64)
    fid = np.asarray(mesh.face_id, np.int64)
    v = np.asarray(mesh.vert_properties)[:, :3]
    kinds = np.where(fid >= 4, fid % 4, fid)
    if alone is not None:
        return v, tri, kinds, np.full(len(tri), alone, np.int64), []
    edges = np.concatenate([tri[:, [0, 1]], tri[:, [1, 2]]])
    n_parts, label = connected_components(coo_matrix((np.ones(len(edges)), (edges[:, 0], edges[:, 1])),
                                                     shape=(len(v), len(v))), directed=False)
    part = label[tri[:, 0]]
    tool = fid >= 4
    owner = fid[tool] // 4 - 1
    part_shard = np.full(n_parts, -1, np.int64)
    part_shard[part[tool]] = owner
    mixed = np.zeros(n_parts, bool)
    mixed[part[tool][part_shard[part[tool]] != owner]] = True
    lost = sorted(set(owner[mixed[part[tool]]].tolist()))
    if np.any(part_shard[part[~tool]] < 0):
        return v, tri[:0], kinds[:0], np.zeros(0, np.int64), None
    keep = ~mixed[part] & ~np.isin(part_shard[part], lost)
    return v, tri[keep], kinds[keep], part_shard[part][keep], lost


def pack(meshes_v: list, meshes_t: list, meshes_k: list, meshes_s: list, density: float) -> Shards:
    """Shards from boolean results (vertices, triangles, kinds, shard of each triangle), with mass properties.

    Each shard's triangles are gathered from the results and its used vertices renumbered from 0.
    """
    from .laminate import empty_shards

    starts = np.cumsum([0] + [len(v) for v in meshes_v[:-1]])
    vertices = np.concatenate(meshes_v) if meshes_v else np.zeros((0, 3))
    tri = np.concatenate([t + s for t, s in zip(meshes_t, starts)]) if meshes_t else np.zeros((0, 3), np.int64)
    kinds = np.concatenate(meshes_k) if meshes_k else np.zeros(0, np.int64)
    shard = np.concatenate(meshes_s) if meshes_s else np.zeros(0, np.int64)
    if len(tri) == 0:
        return empty_shards()
    present, shard = np.unique(shard, return_inverse=True)         # a cell off the glass (none seen) is no shard
    n = len(present)
    order = np.argsort(shard, kind="stable")
    tri, kinds, tri_owner = tri[order], kinds[order], shard[order]
    # vertices: each belongs to one shard's piece; keep those used, grouped by shard
    vertex_owner = np.full(len(vertices), -1, np.int64)
    vertex_owner[tri.ravel()] = np.repeat(tri_owner, 3)
    used = np.nonzero(vertex_owner >= 0)[0]
    used = used[np.argsort(vertex_owner[used], kind="stable")]
    new = np.full(len(vertices), -1, np.int64)
    new[used] = np.arange(len(used))
    vertices, vertex_owner = vertices[used], vertex_owner[used]
    global_tris = new[tri]
    v_counts = np.bincount(vertex_owner, minlength=n)
    t_counts = np.bincount(tri_owner, minlength=n)
    v_start = np.r_[0, np.cumsum(v_counts)[:-1]]
    t_start = np.r_[0, np.cumsum(t_counts)[:-1]]
    triangles = global_tris - v_start[tri_owner][:, None]
    if np.any(kinds == OUTSIDE) or np.any(kinds > OUTSIDE):
        raise FractureError("internal: a cutting tool does not reach through the glass (its cap or skirt was cut)")
    volume, centroid, inertia = mass_properties(vertices, global_tris, tri_owner, vertex_owner, n, density)
    a, b, c = (vertices[global_tris[:, k]] for k in range(3))
    tri_area = 0.5 * np.linalg.norm(np.cross(b - a, c - a), axis=1)
    area = 0.5 * np.bincount(tri_owner, weights=np.where(kinds == FaceKind.SURFACE, tri_area, 0.0), minlength=n)
    return Shards(vertices=vertices, vertex_offsets=v_start.astype(np.uint32), triangles=triangles.astype(np.uint32),
                  triangle_offsets=t_start.astype(np.uint32), face_kinds=kinds.astype(np.uint8), area=area,
                  volume=volume, mass=volume * density, centroid=centroid, inertia=inertia,
                  faces=np.full(n, None, dtype=object))


def shards(points: np.ndarray, normals: np.ndarray, thickness: float, cap: np.ndarray, owner: np.ndarray,
           n_shards: int, rim_edge, density: float, solid: PaneSolid | None = None,
           exact: np.ndarray | None = None) -> Shards:
    """The shards of the cells: cut from ``solid`` with manifold3d, or without one the prisms of :func:`.solid.build`.

    A pane given as a surface with a thickness has for solid exactly the union of those prisms (the cut of
    :func:`.solid.offset_solid` gives them back, proven by the tests), so it takes the prisms' faster path.
    So does every shard of a given solid all of whose cap triangles are ``exact`` (C,) bool: over them the
    solid is exactly the prism (:mod:`.shell`); the others are cut.
    """
    if solid is None:
        return build(points, normals, thickness, cap, owner, n_shards, rim_edge, density, orient=False)
    cap, owner = np.asarray(cap, np.int64), np.asarray(owner, np.int64)
    prism = np.zeros(n_shards, bool)
    if exact is not None:
        prism[owner] = True
        prism[owner[~np.asarray(exact, bool)]] = False
    on = prism[owner]
    if on.all():
        return build(points, normals, thickness, cap, owner, n_shards, rim_edge, density, orient=False)
    if not on.any():
        return cut(solid, points, normals, thickness, cap, owner, n_shards, rim_edge, density)
    rim = _outline_rim(cap, owner, len(points), rim_edge)
    got = [[p] for p in _pieces_of(build(points, normals, thickness, cap[on], owner[on], n_shards, rim, density,
                                         orient=False))]
    for mine, theirs in zip(got, _cut_pieces(solid, points, normals, thickness, cap[~on], owner[~on], n_shards, rim)):
        mine += theirs
    return pack(*got, density)


def _outline_rim(cap: np.ndarray, owner: np.ndarray, n_points: int, rim_edge):
    """``rim_edge`` settled once on every shard's outline, as a test of directed edges (a, b) of any subset.

    (A ``rim_edge`` may tell a crack from the rim by its being walked both ways among the edges it is given.)
    """
    edges, _owner = boundary_edges(cap, owner, n_points)
    g = np.int64(n_points)
    rim_keys = np.unique((edges[:, 0] * g + edges[:, 1])[rim_edge(edges[:, 0], edges[:, 1])])

    def rim(a: np.ndarray, b: np.ndarray) -> np.ndarray:
        return np.isin(np.asarray(a, np.int64) * g + b, rim_keys)

    return rim


def _pieces_of(part: Shards) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Shards as :func:`pack` takes a boolean's result: (vertices, triangles (global), kinds, shard of each)."""
    counts = np.diff(np.r_[part.triangle_offsets.astype(np.int64), len(part.triangles)])
    tri_owner = np.repeat(np.arange(len(counts)), counts)
    triangles = part.triangles.astype(np.int64) + part.vertex_offsets.astype(np.int64)[tri_owner][:, None]
    return part.vertices, triangles, part.face_kinds.astype(np.int64), tri_owner
