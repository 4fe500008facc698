"""Scene files (``config/scenes/*.yaml``): schema, defaults and validation. Pure; no pybullet.

Schema (SI units; poses are ``{position: [x, y, z], rpy: [roll, pitch, yaw]}`` or
``{position: ..., quaternion: [x, y, z, w]}`` in the world frame, Z up):

world:      gravity [3] m/s^2, physics_rate Hz, substeps, solver_iterations, ground bool,
            ground_height m, duration s (sim time to run), seed (pattern seeds derive from it)
panes:      - id, size [w, h] m | outline [[x, y], ...] m (+ holes [[[x, y], ...], ...]) |
              mesh (a curved pane's mid-surface: {primitive: cylinder_section|sphere_globe|bottle|windshield,
              + its size keys in m} | {file: path of an OBJ/STL/PLY/glTF, relative to the scene} |
              {vertices [[x, y, z], ...], triangles [[i, j, k], ...]}; a file or inline mesh with
              ``solid: true`` is a closed thin solid with outward faces instead, whose thickness the
              fracture node measures),
              thickness m (optional for a solid mesh: then 2 volume / area), material (preset name | mapping
              with every material field),
              pose, framed bool
impactors:  - id, shape sphere|box|capsule|mesh, mass kg, radius m (sphere) | size [x, y, z] m (box, full
              extents) | radius m + length m (capsule along its local z; length between the sphere
              centres) | mesh {vertices [[x, y, z], ...]} or {file: name.obj} (convex hull, m; the file
              relative to the scene file), and either pose + velocity [3] m/s
              or keyframes [{time s, position [3] m}, ...] (kinematic, then dynamic)
static:     - id, shape box|mesh, size [x, y, z] m (full extents) | mesh {...}, pose, friction

Defaults: world as :class:`WorldSpec`; a pose's position and rotation 0; panes framed true, no holes;
impactor velocity [0, 0, 0]; static shape box, friction 0.8. The README's "Scene files" table lists them.
"""

from __future__ import annotations

import dataclasses
import math
import pathlib
from typing import Any

import numpy as np
import yaml
from glass_fracture_api import MATERIAL_FIELDS, quaternion_from_rpy, quaternion_matrix
from glass_fracture_api.materials import OPTIONAL as OPTIONAL_MATERIAL_FIELDS

from .scene_fields import SceneError, boolean, check_keys, fail, integer, mapping, number, points, require, text, vector


@dataclasses.dataclass
class Pose:
    position: np.ndarray               # (3,) m
    quaternion: np.ndarray             # (4,) x, y, z, w

    def matrix(self) -> np.ndarray:
        """The rotation (3, 3) of this pose."""
        return quaternion_matrix(self.quaternion)


@dataclasses.dataclass
class WorldSpec:
    gravity: np.ndarray = dataclasses.field(default_factory=lambda: np.array([0.0, 0.0, -9.81]))
    physics_rate: float = 240.0        # Hz
    substeps: int = 1
    solver_iterations: int = 30
    ground: bool = True
    ground_height: float = 0.0         # m
    duration: float = 3.0              # s of sim time
    seed: int = 1


@dataclasses.dataclass
class PaneSpec:
    id: str
    outline: np.ndarray                # (N, 2) m, pane frame
    holes: list[np.ndarray]
    thickness: float                   # m
    material: str | dict               # preset name or custom values
    pose: Pose
    framed: bool
    mesh: tuple[np.ndarray, np.ndarray] | None = None   # curved pane: mid-surface (V, 3) m and (T, 3) triangles
    solid: bool = False                # the mesh is a closed thin solid (outward faces), not a mid-surface


@dataclasses.dataclass
class ImpactorSpec:
    id: str
    shape: str                         # sphere | box | capsule | mesh
    mass: float                        # kg
    radius: float                      # m, bounding-sphere radius (sphere radius for spheres)
    size: np.ndarray | None            # (3,) m for boxes
    vertices: np.ndarray | None        # (k, 3) m for meshes
    pose: Pose
    velocity: np.ndarray               # (3,) m/s
    keyframes: list[tuple[float, np.ndarray]]
    length: float = 0.0                # m, capsules: distance of the two sphere centres (along local z)
    rounding: float = 0.0              # m, capsule and sphere radius around the support points
    support: np.ndarray = dataclasses.field(default_factory=lambda: np.zeros((1, 3)))   # (k, 3) m, body frame

    def __post_init__(self):
        """The shape as points (body frame, m) plus a rounding radius: the shape is their hull grown by it."""
        if self.shape == "sphere":
            self.support, self.rounding = np.zeros((1, 3)), self.radius
        elif self.shape == "capsule":               # rounding: the capsule's own radius, given
            self.support = np.array([[0.0, 0.0, -self.length / 2], [0.0, 0.0, self.length / 2]])
        elif self.shape == "box":
            corners = np.array([[x, y, z] for x in (-1, 1) for y in (-1, 1) for z in (-1, 1)], float)
            self.support, self.rounding = corners * (np.asarray(self.size) / 2), 0.0
        else:
            self.support, self.rounding = np.asarray(self.vertices, float), 0.0


@dataclasses.dataclass
class StaticSpec:
    id: str
    shape: str
    size: np.ndarray | None
    vertices: np.ndarray | None
    pose: Pose
    friction: float


@dataclasses.dataclass
class Scene:
    world: WorldSpec
    panes: list[PaneSpec]
    impactors: list[ImpactorSpec]
    static: list[StaticSpec]
    source: str = "<scene>"


def _pose(where, data) -> Pose:
    data = mapping(where, data, "pose")
    unknown = set(data) - {"position", "rpy", "quaternion"}
    if unknown:
        fail(where, sorted(unknown)[0], data[sorted(unknown)[0]], "position, rpy or quaternion")
    position = vector(where, "position", data.get("position", [0, 0, 0]), 3, "(m)")
    if "rpy" in data and "quaternion" in data:
        fail(where, "quaternion", data["quaternion"], "either rpy or quaternion, not both")
    if "quaternion" in data:
        q = vector(where, "quaternion", data["quaternion"], 4)
        if np.linalg.norm(q) < 1e-9:
            fail(where, "quaternion", data["quaternion"], "a non-zero quaternion [x, y, z, w]")
        q = q / np.linalg.norm(q)
    else:
        q = quaternion_from_rpy(*vector(where, "rpy", data.get("rpy", [0, 0, 0]), 3, "(rad)"))
    return Pose(position, q)


# -- sections ------------------------------------------------------------------------------------
def _world(data) -> WorldSpec:
    where = "world"
    data = mapping(where, data or {}, "world")
    check_keys(where, data, {"gravity", "physics_rate", "substeps", "solver_iterations", "ground",
                              "ground_height", "duration", "seed"})
    w = WorldSpec()
    if "gravity" in data:
        w.gravity = vector(where, "gravity", data["gravity"], 3, "(m/s^2)")
    if "physics_rate" in data:
        w.physics_rate = number(where, "physics_rate", data["physics_rate"], 10, 100000, unit="Hz")
    if "substeps" in data:
        w.substeps = integer(where, "substeps", data["substeps"], 1, 100)
    if "solver_iterations" in data:
        w.solver_iterations = integer(where, "solver_iterations", data["solver_iterations"], 1, 10000)
    if "ground" in data:
        w.ground = boolean(where, "ground", data["ground"])
    if "ground_height" in data:
        w.ground_height = number(where, "ground_height", data["ground_height"], -1e4, 1e4, unit="m")
    if "duration" in data:
        w.duration = number(where, "duration", data["duration"], 0, 1e6, low_open=True, unit="s")
    if "seed" in data:
        w.seed = integer(where, "seed", data["seed"], 0, 2**63 - 1)
    return w


def _material(where, value):
    if isinstance(value, str) and value:
        return value
    if isinstance(value, dict):
        value = {**OPTIONAL_MATERIAL_FIELDS, **value}      # no ion-exchanged layer, brittle, unless given
        for field in MATERIAL_FIELDS:
            number(where, f"material.{field}", require(where, value, field, "every material field: "
                                                         + ", ".join(MATERIAL_FIELDS)), unit="(SI)")
        return dict(value)
    fail(where, "material", value, "a preset name or a mapping of " + ", ".join(MATERIAL_FIELDS))


def _pane(i, data, source_dir=None) -> PaneSpec:
    where = f"panes[{i}]"
    data = mapping(where, data, where)
    check_keys(where, data, {"id", "size", "outline", "holes", "thickness", "material", "pose", "framed", "mesh"})
    pane_id = text(where, "id", require(where, data, "id", "a non-empty string"))
    if sum(key in data for key in ("size", "outline", "mesh")) > 1:
        fail(where, "mesh" if "mesh" in data else "outline", data.get("mesh", data.get("outline")),
              "one of size, outline or mesh")
    mesh, solid = _pane_mesh(where, data["mesh"], source_dir) if "mesh" in data else (None, False)
    if mesh is not None:
        lo, hi = mesh[0][:, :2].min(axis=0), mesh[0][:, :2].max(axis=0)
        outline = np.array([[lo[0], lo[1]], [hi[0], lo[1]], [hi[0], hi[1]], [lo[0], hi[1]]])   # its footprint
    elif "outline" in data:
        outline = points(where, "outline", data["outline"], 2)
    else:
        w, h = vector(where, "size", require(where, data, "size", "[width, height] in m, or outline"), 2, "(m)")
        if w <= 0 or h <= 0:
            fail(where, "size", data["size"], "[width, height] > 0 (m)")
        outline = np.array([[-w / 2, -h / 2], [w / 2, -h / 2], [w / 2, h / 2], [-w / 2, h / 2]])
    holes = [points(where, f"holes[{k}]", hole, 2) for k, hole in enumerate(data.get("holes", []) or [])]
    if solid and "thickness" not in data:
        thickness = _solid_thickness(*mesh)
    else:
        thickness = number(where, "thickness", require(where, data, "thickness", "a number in (0, 1] m"),
                            0, 1, low_open=True, unit="m")
    material = _material(where, require(where, data, "material", "a preset name or custom values"))
    framed = boolean(where, "framed", data.get("framed", True))
    return PaneSpec(pane_id, outline, holes, thickness, material, _pose(f"{where}.pose", data.get("pose", {})), framed,
                    mesh, solid)


def _solid_thickness(vertices: np.ndarray, triangles: np.ndarray) -> float:
    """m: a thin closed solid's thickness, 2 V / A (its volume over half its surface area)."""
    a, b, c = (vertices[triangles[:, k]] for k in range(3))
    volume = float(np.einsum("ij,ij->i", a, np.cross(b, c)).sum()) / 6.0
    area = 0.5 * float(np.linalg.norm(np.cross(b - a, c - a), axis=1).sum())
    return 2.0 * volume / area


def _check_solid(where: str, vertices: np.ndarray, triangles: np.ndarray) -> None:
    """A closed (every edge in two triangles, once each way), outward-facing (positive volume) mesh."""
    edges = np.concatenate([triangles[:, [0, 1]], triangles[:, [1, 2]], triangles[:, [2, 0]]])
    n = len(vertices)
    directed = np.unique(edges[:, 0] * n + edges[:, 1], return_counts=True)
    reverse = np.isin(directed[0], edges[:, 1] * n + edges[:, 0])
    if np.any(directed[1] > 1) or not np.all(reverse):
        open_edges = int(np.count_nonzero(~reverse))
        fail(where, "mesh.solid", True, f"a closed, consistently oriented mesh ({open_edges} edges have no "
              f"twin, {int(np.count_nonzero(directed[1] > 1))} are used twice the same way)")
    if not _solid_thickness(vertices, triangles) > 0:
        fail(where, "mesh.solid", True, "a closed mesh with outward faces (its volume comes out negative)")


def _pane_mesh(where: str, value: Any, source_dir: pathlib.Path | None) -> tuple[tuple[np.ndarray, np.ndarray], bool]:
    """A curved pane's mesh from a primitive, a mesh file or inline vertices and triangles, and whether it is a
    closed thin solid (``solid: true``) rather than a mid-surface."""
    from glass_fracture_api import FractureError, shapes

    mesh = dict(mapping(where, value, "mesh"))
    solid = boolean(where, "mesh.solid", mesh.pop("solid", False))
    if solid and "primitive" in mesh:
        fail(where, "mesh.solid", True, "false for a primitive (a mid-surface); true for a file or inline mesh")
    if "primitive" in mesh:
        size = {k: number(where, f"mesh.{k}", v, 0, 1e3, low_open=True, unit="m")
                for k, v in mesh.items() if k != "primitive"}
        try:
            vertices, triangles = shapes.primitive(str(mesh["primitive"]), **size)
        except FractureError as exc:
            fail(where, "mesh", value, str(exc))
    elif "file" in mesh:
        import trimesh

        path = pathlib.Path(str(mesh["file"]))
        if not path.is_absolute() and source_dir is not None:
            path = source_dir / path
        try:
            loaded = trimesh.load(str(path), force="mesh", process=True)
        except Exception as exc:                 # trimesh raises many kinds
            fail(where, "mesh.file", mesh["file"], f"a readable OBJ/STL/PLY/glTF file ({exc})")
        vertices, triangles = np.asarray(loaded.vertices, float), np.asarray(loaded.faces, np.int64)
    else:
        vertices = points(where, "mesh.vertices", require(where, mesh, "vertices", "[[x, y, z], ...] m"), 3)
        triangles = np.asarray(require(where, mesh, "triangles", "[[i, j, k], ...]"))
        if triangles.ndim != 2 or triangles.shape[1] != 3 or triangles.min() < 0 or triangles.max() >= len(vertices):
            fail(where, "mesh.triangles", mesh["triangles"], f"index triples in 0..{len(vertices) - 1}")
    if len(triangles) == 0:
        fail(where, "mesh", value, "a mesh with at least one triangle")
    vertices, triangles = np.asarray(vertices, float), np.asarray(triangles, np.int64)
    if solid:
        _check_solid(where, vertices, triangles)
    return (vertices, triangles), solid


def _obj_vertices(where: str, name: Any, base: pathlib.Path | None) -> np.ndarray:
    """The vertices (m) of a Wavefront OBJ file (``v x y z`` lines), relative to the scene file's folder."""
    accepted = "a readable OBJ file with at least 4 vertices (m), relative to the scene file"
    if not isinstance(name, str) or not name:
        fail(where, "mesh.file", name, accepted)
    path = pathlib.Path(name) if base is None else base / name
    try:
        lines = path.read_text().splitlines()
    except (OSError, UnicodeDecodeError):
        fail(where, "mesh.file", name, accepted)
    try:
        points = np.array([[float(v) for v in line.split()[1:4]] for line in lines if line.startswith("v ")])
    except ValueError:
        fail(where, "mesh.file", name, accepted)
    if points.ndim != 2 or len(points) < 4 or points.shape[1] != 3 or not np.all(np.isfinite(points)):
        fail(where, "mesh.file", name, accepted)
    return points


def _impactor(i, data, base=None) -> ImpactorSpec:
    where = f"impactors[{i}]"
    data = mapping(where, data, where)
    check_keys(where, data, {"id", "shape", "mass", "radius", "length", "size", "mesh", "pose", "velocity",
                              "keyframes"})
    imp_id = text(where, "id", require(where, data, "id", "a non-empty string"))
    shape = require(where, data, "shape", "sphere, box, capsule or mesh")
    if shape not in ("sphere", "box", "capsule", "mesh"):
        fail(where, "shape", shape, "sphere, box, capsule or mesh")
    mass = number(where, "mass", require(where, data, "mass", "a number > 0 kg"), 0, 1e6, low_open=True, unit="kg")
    size = vertices = None
    length = rounding = 0.0
    if shape in ("sphere", "capsule"):
        radius = number(where, "radius", require(where, data, "radius", "a number > 0 m"), 0, 100, low_open=True,
                         unit="m")
        if shape == "capsule":
            length = number(where, "length", require(where, data, "length", "a number >= 0 m"), 0, 100, unit="m")
            rounding, radius = radius, radius + length / 2
    elif shape == "box":
        size = vector(where, "size", require(where, data, "size", "[x, y, z] > 0 m"), 3, "(m)")
        if np.any(size <= 0):
            fail(where, "size", data["size"], "[x, y, z] > 0 (m)")
        radius = float(np.linalg.norm(size) / 2)
    else:
        mesh = mapping(where, require(where, data, "mesh", "{vertices: [[x, y, z], ...]} or {file: name.obj}"),
                        "mesh")
        if "file" in mesh:
            vertices = _obj_vertices(where, mesh["file"], base)
        else:
            vertices = points(where, "mesh.vertices", require(where, mesh, "vertices", "a list of [x, y, z] points"),
                               3)
        radius = float(np.linalg.norm(vertices, axis=1).max())
    keyframes = []
    if "keyframes" in data:
        if "velocity" in data:
            fail(where, "velocity", data["velocity"], "either velocity or keyframes, not both")
        raw = data["keyframes"]
        if not isinstance(raw, list) or len(raw) < 2:
            fail(where, "keyframes", raw, "a list of at least 2 {time, position} keys")
        last = -math.inf
        for k, key in enumerate(raw):
            kw = f"{where}.keyframes[{k}]"
            key = mapping(kw, key, "keyframe")
            t = number(kw, "time", require(kw, key, "time", "a number >= 0 s"), 0, 1e6, unit="s")
            if t <= last:
                fail(kw, "time", t, f"a time after the previous key ({last:g} s)")
            last = t
            keyframes.append((t, vector(kw, "position", require(kw, key, "position", "[x, y, z] m"), 3, "(m)")))
        pose = Pose(keyframes[0][1].copy(), _pose(f"{where}.pose", data.get("pose", {})).quaternion)
        velocity = np.zeros(3)
    else:
        pose = _pose(f"{where}.pose", require(where, data, "pose", "{position: [x, y, z]} or keyframes"))
        velocity = vector(where, "velocity", data.get("velocity", [0, 0, 0]), 3, "(m/s)")
    return ImpactorSpec(imp_id, shape, mass, radius, size, vertices, pose, velocity, keyframes, length, rounding)


def _static(i, data) -> StaticSpec:
    where = f"static[{i}]"
    data = mapping(where, data, where)
    check_keys(where, data, {"id", "shape", "size", "mesh", "pose", "friction"})
    sid = text(where, "id", require(where, data, "id", "a non-empty string"))
    shape = data.get("shape", "box")
    size = vertices = None
    if shape == "box":
        size = vector(where, "size", require(where, data, "size", "[x, y, z] > 0 m"), 3, "(m)")
        if np.any(size <= 0):
            fail(where, "size", data["size"], "[x, y, z] > 0 (m)")
    elif shape == "mesh":
        mesh = mapping(where, require(where, data, "mesh", "{vertices: ...}"), "mesh")
        vertices = points(where, "mesh.vertices", require(where, mesh, "vertices", "[x, y, z] points"), 3)
    else:
        fail(where, "shape", shape, "box or mesh")
    friction = number(where, "friction", data.get("friction", 0.8), 0, 10)
    return StaticSpec(sid, shape, size, vertices, _pose(f"{where}.pose", data.get("pose", {})), friction)


def _list(data, key) -> list:
    value = data.get(key, []) or []
    if not isinstance(value, list):
        fail("scene", key, value, "a list")
    return value


def parse_scene(data: Any, source: str = "<scene>", materials=None, source_dir=None) -> Scene:
    """Validate a loaded scene mapping; ``materials`` (names) checks preset names up front.

    ``source_dir``: where a pane's or an impactor's relative ``mesh.file`` is looked up (the scene file's folder).
    """
    if not isinstance(data, dict):
        raise SceneError(f"{source}: the file must hold a mapping with world, panes, impactors, static")
    check_keys(source, data, {"world", "panes", "impactors", "static"})
    try:
        scene = Scene(_world(data.get("world")), [_pane(i, p, source_dir) for i, p in enumerate(_list(data, "panes"))],
                      [_impactor(i, p, source_dir) for i, p in enumerate(_list(data, "impactors"))],
                      [_static(i, p) for i, p in enumerate(_list(data, "static"))], source)
    except SceneError as exc:
        raise SceneError(f"{source}: {exc}") from None
    if not scene.panes:
        raise SceneError(f"{source}: missing key 'panes' (accepted: a list of at least one pane)")
    ids = [p.id for p in scene.panes] + [m.id for m in scene.impactors] + [s.id for s in scene.static]
    dupes = sorted({i for i in ids if ids.count(i) > 1})
    if dupes:
        raise SceneError(f"{source}: key 'id' = {dupes[0]!r} is used twice (accepted: unique ids)")
    if materials is not None:
        for i, pane in enumerate(scene.panes):
            if isinstance(pane.material, str) and pane.material not in materials:
                raise SceneError(f"{source}: panes[{i}]: key 'material' = {pane.material!r} "
                                 f"(accepted: {', '.join(sorted(materials))}, or custom values)")
    _check_overlaps(scene)
    return scene


def _check_overlaps(scene: Scene) -> None:
    """No impactor may start inside a pane (it would never make a first contact)."""
    import shapely   # local: keeps the schema importable without GEOS for docs tools

    for pane in scene.panes:
        if pane.mesh is not None:
            _check_mesh_overlaps(scene, pane)
            continue
        polygon = shapely.Polygon(pane.outline, pane.holes)
        if not polygon.is_valid:
            raise SceneError(f"{scene.source}: pane '{pane.id}': key 'outline' is not a simple polygon "
                             f"({shapely.is_valid_reason(polygon)})")
        rot = pane.pose.matrix()
        for imp in scene.impactors:
            local = rot.T @ (imp.pose.position - pane.pose.position)
            inside_slab = abs(local[2]) < pane.thickness / 2 + imp.radius
            near = polygon.distance(shapely.Point(local[:2])) < imp.radius
            if inside_slab and near:
                raise SceneError(f"{scene.source}: impactors '{imp.id}': key 'pose.position' = "
                                 f"{imp.pose.position.tolist()} starts inside pane '{pane.id}' "
                                 f"(accepted: at least radius {imp.radius:g} m clear of the pane)")


def _check_mesh_overlaps(scene: Scene, pane: PaneSpec) -> None:
    """No impactor may start within its radius of a curved pane's mid-surface vertices (a coarse check)."""
    rot = pane.pose.matrix()
    vertices = pane.mesh[0]
    for imp in scene.impactors:
        local = rot.T @ (imp.pose.position - pane.pose.position)
        reach = imp.radius + (0.0 if pane.solid else pane.thickness / 2)     # a solid's faces are its vertices
        if float(np.linalg.norm(vertices - local, axis=1).min()) < reach:
            raise SceneError(f"{scene.source}: impactors '{imp.id}': key 'pose.position' = "
                             f"{imp.pose.position.tolist()} starts inside pane '{pane.id}' "
                             f"(accepted: at least radius {imp.radius:g} m clear of the pane)")


def load_scene(path, materials=None) -> Scene:
    path = pathlib.Path(path)
    try:
        data = yaml.safe_load(path.read_text())
    except OSError as exc:
        raise SceneError(f"{path}: cannot read ({exc.strerror})") from None
    except yaml.YAMLError as exc:
        raise SceneError(f"{path}: not valid YAML ({exc})") from None
    return parse_scene(data, path.name, materials, path.parent)
