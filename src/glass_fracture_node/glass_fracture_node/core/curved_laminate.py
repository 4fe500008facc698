"""Laminated glass on a curved pane: every ply breaks on its own offset surface; the interlayer and its bonds.

The make-up, the correlation of the plies' patterns, the tear model and the bonds are those of flat
laminates (:mod:`.laminate`); here they are laid out in the surface's geometry:

* Ply ``i`` is the mid-surface moved along its unit vertex normals to the middle of the ply's range
  (:func:`.laminate.layer_z`, ply 0 on the impact side), with the ply's glass thickness. Each ply is its own
  :class:`.surface.Surface` (same triangles): it gets its own geodesic polar chart round the impact, and
  its pattern and shards are laid out on it as on a monolithic curved pane of that thickness, so crack
  spacing on each ply is geodesic on that ply.
* An annealed (or heat-strengthened, brittle polymer) ply gets the spider web (:func:`.laminate.spider_web_pattern`:
  a far ply follows ply 0's radial directions); a tempered ply dices over its whole surface
  (:mod:`.curved_dicing`) on its own seed stream (:func:`.laminate.ply_seed`); another type falls back to the
  spider web and says so. Where the ply's polar chart leaves out glass (a bottle's far side), the spider web is
  walked in the polar plane and carried onto the whole ply's chart (:mod:`.geodesic_pattern`), as on a
  monolithic pane. A pane whose one chart is cut open along a seam (:func:`.flatten.seamed`: a bottle, a tube)
  has every ply cut open along the mid-surface's seam, so that the plies' charts match triangle for triangle;
  faces either side of it are sewn into one shard where no crack runs along it (:func:`.seam.join`).
* The interlayer sheets lie in :func:`.laminate.layer_z`'s sheet ranges along the normal. Their volume is
  their mid-surface's area (less the tear) times the sheet thickness. A torn sheet's hole is a geodesic
  circle round the impact, reported in the impact's geodesic polar chart of the pane's mid-surface.
* Bonds: every shard of the two plies next to a sheet adheres over its surface area outside the debonded
  geodesic disc (radius: impactor radius + the glass's thickness), as on flat panes.
* Joints: the flat joint model in one chart of the mid-surface, pivots on the curved sheet (:mod:`.curved_joints`).

``ply_z`` and ``interlayer_z`` are offsets along the mid-surface's normal (m), the curved counterpart of the
flat pane's z.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import shapely

from . import curved_dicing, geodesic_pattern, laminate
from .chart import Chart, chart, insert_point
from .curved_joints import curved_joints
from .curved_radial import chart_area
from .curved_shards import shards_on_surface
from .errors import FractureError
from .flatten import whole
from .faces import merge_slivers, split
from .pattern import CrackPattern
from .shards import Shards
from .surface import Surface


@dataclasses.dataclass
class PlyLayout:
    """One ply as laid out: its surface, the chart its cells are in, and its cells (before any solid is built)."""

    surface: Surface
    log_chart: Chart                # geodesic polar chart of the ply round the impact
    chart: Chart                    # the chart of ``faces`` (the log chart, or the flattening of a diced ply)
    faces: np.ndarray               # (n,) shapely Polygons in ``chart`` (m)
    pattern: CrackPattern           # in ``chart`` (empty for a diced ply)
    release_time: np.ndarray        # (n,) s, per face (shards past the chart, after them, are released at 0)
    thickness: float                # m, the ply's glass
    join_seam: bool = False         # cracks carried across a seam: the faces either side are one shard there
    groups: np.ndarray | None = None  # (n,) faces of one cell either side of a seam (diced), or None

    def build_shards(self, density: float):
        """The ply's shard solids (:func:`.curved_shards.shards_on_surface`). Changes the layout: ``faces`` and
        ``release_time`` become the shards' (a shard joined across a seam is its faces' MultiPolygon in ``chart``)."""
        part, shard_of = shards_on_surface(self.chart, self.faces, self.thickness, density, join_seam=self.join_seam,
                                           groups=self.groups, return_faces=True)
        if len(self.faces) and not np.array_equal(shard_of, np.arange(len(self.faces))):
            order = np.argsort(shard_of, kind="stable")
            self.faces = shapely.multipolygons(self.faces[order], indices=shard_of[order])
            release = np.full(int(shard_of.max()) + 1, np.inf)
            np.minimum.at(release, shard_of, self.release_time)
            self.release_time = release
        return part


def ply_surfaces(surface: Surface, point: np.ndarray, normal: np.ndarray, material, pane_thickness: float,
                 impact_side: float):
    """Each ply's surface with the impact made a vertex, the ply and sheet z ranges, and the ply thickness (m).

    ``surface`` is the pane's mid-surface as given (not yet split at the impact) and ``point``, ``normal`` the
    impact on it. Each ply surface is that mesh moved along its unit vertex normals to the middle of the ply's
    z range (an offset along the normal); the impact, moved the same way, is then inserted into each ply on
    its own (splitting first and offsetting after would fold the slivers an impact near a vertex leaves).
    Returns (list of (ply surface, impact vertex), ply z (plies, 2), sheet z (sheets, 2), ply thickness).
    """
    h = laminate.ply_thickness(material, pane_thickness)
    ply_z, sheet_z = laminate.layer_z(material, pane_thickness, impact_side)
    normals = surface.normals()
    plies = []
    for z in ply_z:
        offset = Surface(surface.vertices + float(z.mean()) * normals, surface.triangles)
        ply_surface, source, _off = insert_point(offset, point + float(z.mean()) * normal)
        plies.append((ply_surface, source))
    return plies, ply_z, sheet_z, h


def lay_out(surface: Surface, point: np.ndarray, normal: np.ndarray, values, seed: int, material,
            pane_thickness: float, impact_side: float, label: str = "pane", path: np.ndarray | None = None
            ) -> tuple[list[PlyLayout], np.ndarray, np.ndarray, list[str]]:
    """Every ply's cells (ply 0 first), the ply and sheet z ranges, and notes; see the module doc and
    :func:`ply_surfaces` for the arguments. ``path``: the seam the mid-surface's one chart is cut open along
    (:func:`.flatten.seamed`), if it is: every ply is cut open along it too, so their charts match."""
    plies, ply_z, sheet_z, h = ply_surfaces(surface, point, normal, material, pane_thickness, impact_side)
    kind = laminate.ply_kind(material, h)
    notes: list[str] = []
    out: list[PlyLayout] = []
    min_area = values["min_shard_area"]
    for i, (ply_surface, source) in enumerate(plies):
        log_chart = chart(ply_surface, source)
        impact = log_chart.uv[source]
        if kind == "tempered":
            rng = np.random.default_rng(np.random.SeedSequence(laminate.ply_seed(seed, i)).spawn(4)[3])
            diced = curved_dicing.dice(ply_surface, source, log_chart, values, rng, label, path)
            path = diced.chart.cut if path is None else path
            empty = CrackPattern([], np.zeros(0, np.uint8), impact, headings=np.zeros(0))
            out.append(PlyLayout(ply_surface, log_chart, diced.chart, diced.faces, empty, diced.release_time, h,
                                 groups=diced.groups))
            continue
        if kind not in ("annealed", "heat_strengthened", "polymer_brittle"):
            note = f"ply glass type '{kind}' has no curved ply generator yet: spider-web pattern used"
            if note not in notes:
                notes.append(note)
        first = out[0].pattern if out else None
        flat = _carried_chart(ply_surface, source, log_chart, label, path)
        if flat is None:
            ply = laminate.Ply(log_chart.polygon, impact, dict(values), int(seed), i, first, h, material.density,
                               min_area)
            cracks = laminate.spider_web_pattern(ply)
            faces = merge_slivers(split(log_chart.polygon, cracks), min_area)
            out.append(PlyLayout(ply_surface, log_chart, log_chart, faces, cracks, np.zeros(len(faces)), h))
            continue
        # cracks past the log map's chart: walked in the polar plane, carried onto the whole ply's chart
        path = flat.cut if path is None else path
        reach = geodesic_pattern.reach(ply_surface, source)
        ply = laminate.Ply(geodesic_pattern.domain(log_chart, reach), impact, dict(values), int(seed), i, first, h,
                           material.density, min_area)
        edge = float(np.sqrt(np.median(ply_surface.triangle_areas())))
        cracks, _carried_from = geodesic_pattern.carry(laminate.spider_web_pattern(ply), log_chart, flat,
                                                       geodesic_pattern.CARRY_SPACING * edge)
        scale = float(np.median(chart_area(flat) / flat.surface.triangle_areas()))
        faces = merge_slivers(split(flat.polygon, cracks), min_area * scale)
        out.append(PlyLayout(ply_surface, log_chart, flat, faces, cracks, np.zeros(len(faces)), h,
                             join_seam=flat.seam is not None))
    return out, ply_z, sheet_z, notes


def _carried_chart(surface: Surface, source: int, log_chart: Chart, label: str, path) -> Chart | None:
    """The whole ply's chart its cracks are carried onto (:mod:`.geodesic_pattern`), or None where the log map's
    chart leaves out under :data:`.geodesic_pattern.CARRY_MIN_SHARE` of it (and no seam is given), or the ply has no
    single chart (neither disc-like nor a tube open at both ends)."""
    areas = surface.triangle_areas()
    if float(areas[~log_chart.inside].sum()) < geodesic_pattern.CARRY_MIN_SHARE * float(areas.sum()) and path is None:
        return None
    try:
        return whole(surface, source, label, path)
    except FractureError:
        return None


def report(layouts: list[PlyLayout], shards: list[Shards], surface: Surface, normals: np.ndarray, mid_chart: Chart,
           material, ply_z: np.ndarray, sheet_z: np.ndarray, impactor_radius: float, impact_energy: float,
           tear_limit: float, notes: list[str], common: Chart | None = None) -> laminate.LaminateReport:
    """The laminate's plies, interlayer and bonds (module doc); ``shards`` per ply, in ``layouts`` order;
    ``common`` the mid-surface's chart cut open along the plies' seam, if they have one."""
    h = layouts[0].thickness
    ply = np.repeat(np.arange(len(shards)), [len(s) for s in shards]).astype(np.uint8)
    intact = impact_energy < tear_limit
    t_i = material.interlayer_thickness
    source = mid_chart.source
    if intact:
        hole, hole_area = np.zeros((0, 2)), 0.0
    else:
        radius = max(impactor_radius, 0.5 * h)
        phi = 2.0 * math.pi * np.arange(laminate.HOLE_SEGMENTS) / laminate.HOLE_SEGMENTS
        ring = mid_chart.uv[source] + radius * np.stack([np.cos(phi), np.sin(phi)], axis=1)
        cut = shapely.intersection(shapely.Polygon(ring), mid_chart.polygon)
        hole = shapely.get_coordinates(shapely.get_exterior_ring(cut))[:-1] if not cut.is_empty else np.zeros((0, 2))
        hole_area = float(cut.area)
    sheet_area = [Surface(surface.vertices + float(z.mean()) * normals, surface.triangles).area() for z in sheet_z]
    volume = (float(np.sum(sheet_area)) - hole_area * len(sheet_z)) * t_i
    debond = impactor_radius + len(layouts) * h
    bonded = np.concatenate([bonded_area(lay, s, debond) for lay, s in zip(layouts, shards)])
    bond_shard, bond_sheet, bond_area = laminate.sheet_bonds(ply, bonded, len(sheet_z))
    found, joint_notes = curved_joints(layouts, shards, mid_chart, ply, ply_z, sheet_z, t_i, bond_shard, bond_sheet,
                                       bond_area, bool(intact), hole, material, common=common)
    return laminate.LaminateReport(
        ply=ply, ply_z=ply_z, interlayer_z=sheet_z, interlayer_thickness=t_i, interlayer_intact=bool(intact),
        interlayer_hole=hole, interlayer_volume=float(volume),
        interlayer_mass=float(volume * material.interlayer_density),
        tear_energy=float(tear_limit), impact_energy=float(impact_energy),
        bond_shard=bond_shard, bond_sheet=bond_sheet, bond_area=bond_area, notes=notes + joint_notes, joints=found)


def bonded_area(layout: PlyLayout, shards: Shards, radius: float) -> np.ndarray:
    """Per shard of one ply: its surface area (m^2) outside the geodesic disc of ``radius`` m round the impact."""
    log_chart = layout.log_chart
    disc = shapely.intersection(shapely.Point(log_chart.uv[log_chart.source]).buffer(radius, quad_segs=16),
                                log_chart.polygon)
    if disc.is_empty:
        return shards.area.copy()
    if layout.chart is not log_chart:                    # the disc in the faces' chart, triangle by triangle
        ring = shapely.get_coordinates(shapely.get_exterior_ring(disc))
        tri = log_chart.locate(ring)
        bary = log_chart.barycentric(ring, tri)
        disc = shapely.make_valid(shapely.Polygon(np.einsum("ik,ikj->ij", bary,
                                                            layout.chart.uv[layout.chart.surface.triangles[tri]])))
    faces = layout.faces
    outside = shapely.area(shapely.difference(faces, disc))
    share = np.ones(len(shards))                         # shards past the chart (beyond the cut locus): all bonded
    share[:len(faces)] = np.clip(outside / np.maximum(shapely.area(faces), 1e-300), 0.0, 1.0)
    return shards.area * share
