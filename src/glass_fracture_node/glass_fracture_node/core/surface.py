"""The mid-surface of a curved pane as a triangle mesh, its primitives, and the geodesic polar chart (log map).

Everything in the pane frame (m). A curved pane is a surface with a thickness: the glass fills
``p + t n(p)`` for ``p`` on the mid-surface and ``|t| <= h/2``, with ``n`` the interpolated unit vertex
normal. Triangles wind counter-clockwise seen from the +normal side.
"""

from __future__ import annotations

import dataclasses

import numpy as np
from glass_fracture_api import shapes
from glass_fracture_api.enums import FaceKind

from .errors import FractureError
from .shell import Offset, pair_solid

#: Refuse meshes larger than this (memory and time guard).
MAX_MESH_VERTICES = 200_000


@dataclasses.dataclass
class PaneSolid:
    """A pane's closed solid: vertices (V, 3) m, outward-wound triangles (T, 3), kinds (T,) SURFACE or EDGE."""

    vertices: np.ndarray
    triangles: np.ndarray
    kinds: np.ndarray
    offset: Offset | None = None    # where it is exactly its mid-surface's offset (:mod:`.shell`)

    def manifold(self):
        """The solid as a manifold3d.Manifold whose face IDs are the triangles' kinds."""
        from .cut import manifold_of
        return manifold_of(self.vertices, self.triangles, self.kinds, "the pane's solid mesh")

    @property
    def volume(self) -> float:
        """Enclosed volume (m^3), by the divergence theorem."""
        a, b, c = (self.vertices[self.triangles[:, k]] for k in range(3))
        return float(np.einsum("ij,ij->i", a, np.cross(b, c)).sum() / 6.0)


@dataclasses.dataclass
class Surface:
    """A mid-surface mesh: vertices (V, 3) m and triangles (T, 3) vertex indices.

    ``normal_field`` (V, 3), if given, are its unit vertex normals (a vertex inserted into a triangle keeps
    the normals' blend there, not renormalised, so that the normal field, and the glass's faces, do not kink
    at it).
    """

    vertices: np.ndarray
    triangles: np.ndarray
    normal_field: np.ndarray | None = None

    def __post_init__(self) -> None:
        self.vertices = np.ascontiguousarray(self.vertices, np.float64)
        self.triangles = np.ascontiguousarray(self.triangles, np.int64)

    def validate(self, label: str = "pane") -> None:
        """A finite, edge-manifold, consistently oriented mesh without degenerate triangles, or FractureError."""
        v, t = self.vertices, self.triangles
        if v.ndim != 2 or v.shape[1] != 3 or len(v) < 3:
            raise FractureError(f"pane '{label}': mesh_vertices needs at least 3 (x, y, z) points, got {v.shape}")
        if len(v) > MAX_MESH_VERTICES:
            raise FractureError(f"pane '{label}': mesh has {len(v)} vertices (accepted: at most {MAX_MESH_VERTICES})")
        if t.ndim != 2 or t.shape[1] != 3 or len(t) < 1:
            raise FractureError(f"pane '{label}': mesh_triangles needs vertex index triples, got {t.size} values")
        if not np.all(np.isfinite(v)) or np.abs(v).max() > 1.0e3:
            raise FractureError(f"pane '{label}': mesh_vertices has a non-finite coordinate or one beyond 1000 m")
        if t.min() < 0 or t.max() >= len(v):
            raise FractureError(f"pane '{label}': mesh_triangles index {int(t.max())} out of range "
                                f"(accepted: 0..{len(v) - 1})")
        area = self.triangle_areas()
        if np.any(area <= 1e-14 * max(1.0, float(np.ptp(v, axis=0).max())) ** 2):
            raise FractureError(f"pane '{label}': mesh has degenerate (zero-area) triangles")
        directed = np.concatenate([t[:, [0, 1]], t[:, [1, 2]], t[:, [2, 0]]])
        key = directed[:, 0] * len(v) + directed[:, 1]
        if len(np.unique(key)) != len(key):
            raise FractureError(f"pane '{label}': mesh is not consistently oriented or not edge-manifold "
                                "(a directed edge is used twice)")

    def triangle_areas(self) -> np.ndarray:
        a, b, c = (self.vertices[self.triangles[:, k]] for k in range(3))
        return 0.5 * np.linalg.norm(np.cross(b - a, c - a), axis=1)

    def area(self) -> float:
        return float(self.triangle_areas().sum())

    def normals(self) -> np.ndarray:
        """Unit vertex normals: the ``normal_field`` if given, else area-weighted from the incident triangles."""
        if self.normal_field is not None:
            return self.normal_field
        a, b, c = (self.vertices[self.triangles[:, k]] for k in range(3))
        face = np.cross(b - a, c - a)
        n = np.zeros_like(self.vertices)
        for k in range(3):
            np.add.at(n, self.triangles[:, k], face)
        length = np.linalg.norm(n, axis=1)
        return n / np.where(length > 0, length, 1.0)[:, None]

    def boundary_edges(self) -> np.ndarray:
        """Directed edges (E, 2) used by one triangle only: the rim, oriented with the triangles."""
        t = self.triangles
        directed = np.concatenate([t[:, [0, 1]], t[:, [1, 2]], t[:, [2, 0]]])
        n = len(self.vertices)
        key = directed[:, 0] * n + directed[:, 1]
        reverse = directed[:, 1] * n + directed[:, 0]
        return directed[~np.isin(key, reverse)]


# ---------------------------------------------------------------- primitives (glass_fracture_api.shapes)

def cylinder_section(*args, **kwargs) -> Surface:
    return Surface(*shapes.cylinder_section(*args, **kwargs))


def sphere_globe(*args, **kwargs) -> Surface:
    return Surface(*shapes.sphere_globe(*args, **kwargs))


def bottle(*args, **kwargs) -> Surface:
    return Surface(*shapes.bottle(*args, **kwargs))


def windshield(*args, **kwargs) -> Surface:
    return Surface(*shapes.windshield(*args, **kwargs))


def primitive(name: str, **size: float) -> Surface:
    """One of :data:`glass_fracture_api.shapes.PRIMITIVES` by name with its size keywords (m), or FractureError."""
    return Surface(*shapes.primitive(name, **size))


def load_mesh(path: str) -> Surface:
    """A mid-surface from a mesh file (OBJ, STL, PLY, glTF: whatever trimesh reads), or FractureError."""
    import trimesh

    try:
        mesh = trimesh.load(path, force="mesh", process=True)
    except Exception as exc:                                    # trimesh raises many kinds
        raise FractureError(f"mesh file '{path}' cannot be read: {exc}") from None
    return Surface(np.asarray(mesh.vertices, float), np.asarray(mesh.faces, np.int64))


#: Edges between triangles whose normals differ by more than this angle split a thin solid's faces from its rim.
SHARP_EDGE = np.radians(60.0)
#: A smooth part of a thin solid narrower than this many thicknesses is its rim.
RIM_WIDTH = 4.0


def thin_solid(vertices: np.ndarray, triangles: np.ndarray, label: str = "pane") -> tuple[Surface, float, PaneSolid]:
    """The mid-surface, thickness (m) and solid of a thin closed solid mesh (outward normals), or FractureError.

    Sharp edges (over 60 degrees) cut the solid into smooth parts; the two largest are the outer and
    inner faces, and the thickness is the median distance from the outer one's vertices to the inner.
    A part narrower than :data:`RIM_WIDTH` thicknesses (twice its area over its perimeter) is rim; the
    others join the face they touch (a bottle's base across its sharp corner). The mid-surface is the
    outer face moved half the thickness inwards along its vertex normals, or, where the faces pair vertex to
    vertex (a surface grown by a thickness, also rounded to float32 as in an STL file), the pairs' midpoints
    with the pairs' vectors over the thickness as normals and the pairs' median distance as thickness
    (:mod:`.shell`: the solid is then exactly the mid-surface's offset there, its faces at +-h/2). The crack
    pattern is laid out on it; the shards are cut from the given solid itself (:mod:`.cut`), faces SURFACE,
    rim EDGE.
    """
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import connected_components

    solid = Surface(vertices, triangles)
    solid.validate(label)
    if len(solid.boundary_edges()):
        raise FractureError(f"pane '{label}': mesh_is_surface = false but the mesh is not closed "
                            f"({len(solid.boundary_edges())} rim edges; accepted: a closed thin solid)")
    v, t = solid.vertices, solid.triangles
    a, b, c = (v[t[:, k]] for k in range(3))
    face_n = np.cross(b - a, c - a)
    face_n /= np.linalg.norm(face_n, axis=1)[:, None]
    edges = np.sort(np.concatenate([t[:, [0, 1]], t[:, [1, 2]], t[:, [2, 0]]]), axis=1)
    owner = np.tile(np.arange(len(t)), 3)
    key = edges[:, 0] * len(v) + edges[:, 1]
    order = np.argsort(key, kind="stable")
    key, owner = key[order], owner[order]
    pair = key[1:] == key[:-1]
    i, j = owner[:-1][pair], owner[1:][pair]
    smooth = np.einsum("ij,ij->i", face_n[i], face_n[j]) > np.cos(SHARP_EDGE)
    i, j = i[smooth], j[smooth]
    graph = coo_matrix((np.ones(2 * len(i)), (np.r_[i, j], np.r_[j, i])), shape=(len(t), len(t)))
    n_parts, labels = connected_components(graph, directed=False)
    area = np.bincount(labels, weights=solid.triangle_areas(), minlength=n_parts)
    if n_parts < 2:
        raise FractureError(f"pane '{label}': the solid has no sharp rim between two faces "
                            "(accepted: a thin shell whose faces meet the rim at over 60 degrees)")
    outer_label, inner_label = np.argsort(area)[::-1][:2]
    thickness = _distance(v[t[labels == outer_label]], v[t[labels == inner_label]])
    if not 0.0 < thickness <= 1.0:
        raise FractureError(f"pane '{label}': the solid's measured thickness {thickness:.4g} m is out of range "
                            "(accepted: (0, 1] m)")
    # rim parts: narrow strips; the rest of the parts are faces, grouped by all their edges (sharp or not)
    part_edges = labels[owner]
    inner_edge = np.zeros(len(key), bool)
    same_part = pair & (part_edges[:-1] == part_edges[1:])
    inner_edge[:-1] |= same_part
    inner_edge[1:] |= same_part
    lengths = np.linalg.norm(v[edges[order, 1]] - v[edges[order, 0]], axis=1)
    perimeter = np.bincount(part_edges, weights=np.where(inner_edge, 0.0, lengths), minlength=n_parts)
    width = 2.0 * area / np.maximum(perimeter, 1e-300)
    rim_part = width < RIM_WIDTH * thickness
    rim_part[[outer_label, inner_label]] = False
    on_face = ~rim_part[labels]
    fi, fj = owner[:-1][pair], owner[1:][pair]
    keep = on_face[fi] & on_face[fj]
    graph = coo_matrix((np.ones(2 * int(keep.sum())), (np.r_[fi[keep], fj[keep]], np.r_[fj[keep], fi[keep]])),
                       shape=(len(t), len(t)))
    _n, sheet = connected_components(graph, directed=False)
    outer = on_face & (sheet == sheet[np.nonzero(labels == outer_label)[0][0]])
    if np.any(outer & (sheet == sheet[np.nonzero(labels == inner_label)[0][0]])):
        raise FractureError(f"pane '{label}': the solid's outer and inner faces meet without a rim between them "
                            "(accepted: a thin shell whose faces meet the rim at over 60 degrees)")
    outer_tris = t[outer]
    used = np.unique(outer_tris)
    remap = np.full(len(v), -1, np.int64)
    remap[used] = np.arange(len(used))
    face = Surface(v[used], remap[outer_tris])
    kinds = np.where(on_face, FaceKind.SURFACE, FaceKind.EDGE).astype(np.uint8)
    paired = pair_solid(v, t, kinds, outer, on_face & ~outer, thickness)
    if paired is None:
        return (Surface(face.vertices - 0.5 * thickness * face.normals(), face.triangles), thickness,
                PaneSolid(v, t, kinds))
    mid, normals, thickness, mid_triangles, offset = paired
    return Surface(mid, mid_triangles, normals), thickness, PaneSolid(v, t, kinds, offset)


def _distance(outer_corners: np.ndarray, inner_tris_corners: np.ndarray) -> float:
    """Median distance (m) from up to 64 vertices of the outer face to the inner face's triangles."""
    import trimesh.triangles

    points = np.unique(outer_corners.reshape(-1, 3), axis=0)
    sample = points[np.linspace(0, len(points) - 1, min(64, len(points))).astype(int)]
    dist = [float(np.linalg.norm(trimesh.triangles.closest_point(inner_tris_corners, np.repeat(
        p[None], len(inner_tris_corners), 0)) - p, axis=1).min()) for p in sample]
    return float(np.median(dist))
