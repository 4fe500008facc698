"""The fracture of a curved (mesh) pane: the flat pattern laid out in the surface's own geometry.

The glass type picks what is laid out (:func:`run_curved`): the radial pattern with annealed glass's
comminution zone (:mod:`.curved_radial`), tempered dicing over the whole surface (:mod:`.curved_dicing`),
chemically strengthened fragments over the whole surface (:mod:`.curved_chemical`), or one layout per ply
of a laminate (:mod:`.curved_laminate`, its joints :mod:`.curved_joints`). Every layout is cells as polygons
in a chart of the surface; :func:`.curved_shards.shards_on_surface` turns them into solids.

1. The impact becomes a vertex of the mid-surface mesh; the log map around it gives the chart
   (:mod:`.chart`): 2-D coordinates whose radius is the geodesic distance from the impact. A pattern over
   the whole pane, or cracks carried past that chart, use the conformal flattening (:mod:`.flatten`).
2. The flat pipeline's laws run unchanged in the chart, with the parameters derived for the pane's
   material, thickness and geodesic reach: the cracks' spacing, lengths and angles at the impact, and the
   fragments' sizes, are those of a flat pane of the same glass.
3. The cells become curved prisms on the glass (:mod:`.curved_shards`); this module checks that their
   volumes fill the pane.
"""

from __future__ import annotations

import dataclasses
import math
import time
from typing import Callable, Mapping

import numpy as np
import shapely
from glass_fracture_api.materials import Material

from . import curved_chemical, curved_dicing, curved_laminate, curved_radial, dicing, geodesic_pattern
from .chart import Chart, chart, insert_point
from .curved_shards import pane_volume, shards_on_surface
from .errors import FractureError
from .flatten import whole
from .geodesic_pattern import CARRY_MIN_SHARE, CARRY_SPACING
from .glass_type import DUCTILE_ELONGATION, GlassType
from .laminate import concat_shards
from .model import check_impactor
from .parameters import derive
from .surface import PaneSolid, Surface

#: How far off the mid-surface (in thicknesses) a contact point may lie.
MAX_OFFSET_THICKNESSES = 1.0


@dataclasses.dataclass
class CurvedPane:
    """A pane given as its mid-surface mesh (pane frame, m) and a thickness (m)."""

    surface: Surface
    thickness: float
    material: Material
    framed: bool = False
    id: str = "pane"
    solid: PaneSolid | None = None  # a closed solid given as the pane (the shards are cut from it)


@dataclasses.dataclass
class CurvedContact:
    """An impact on a curved pane: point (3,) m on either face, velocity (3,) m/s, both in the pane frame."""

    pane: CurvedPane
    point: np.ndarray
    velocity: np.ndarray
    impactor_mass: float
    impactor_radius: float = 0.0
    seed: int = 0
    contact_id: int = 0
    impactor_id: str = ""

    def validate(self) -> None:
        pane = self.pane
        h = pane.thickness
        if not math.isfinite(h) or h <= 0.0 or h > 1.0:
            raise FractureError(f"pane '{pane.id}': thickness = {h!r} m out of range (accepted: (0, 1] m)")
        pane.surface.validate(pane.id)
        point = np.asarray(self.point, float)
        velocity = np.asarray(self.velocity, float)
        if point.shape != (3,) or not np.all(np.isfinite(point)):
            raise FractureError(f"contact point = {point.tolist()} is not a finite (x, y, z) in the pane frame")
        check_impactor(velocity, self.impactor_mass, self.impactor_radius)


@dataclasses.dataclass
class CurvedLayout:
    """What a curved fracture adds to a result: the chart (to lift pattern points) and the impact side."""

    chart: Chart
    side: float                     # +1: impact on the +normal face, -1: on the other
    solid_volume: float             # m^3, of the whole pane
    ply_charts: list | None = None  # laminates: each ply's chart (its pattern's coordinates)
    polar: object = None            # cracks carried past the log map: the pattern as walked, in its polar plane
    carried_from: np.ndarray | None = None   # with ``polar``: each carried polyline's index in it

    def surface_points(self, patterns: list) -> np.ndarray:
        """The cracks of ``patterns`` (one per ply, ply 0 first; one for a monolithic pane) on the glass, (k, 3) m."""
        charts = self.ply_charts or [self.chart]
        lifted = [charts[i].lift(np.concatenate(p.polylines))[0] for i, p in enumerate(patterns) if p.polylines]
        return np.concatenate(lifted) if lifted else np.zeros((0, 3))


def local_frame(normal: np.ndarray) -> np.ndarray:
    """Rows: two unit tangents and the unit normal (a right-handed frame)."""
    n = normal / np.linalg.norm(normal)
    helper = np.array([1.0, 0.0, 0.0]) if abs(n[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    t1 = np.cross(helper, n)
    t1 /= np.linalg.norm(t1)
    return np.stack([t1, np.cross(n, t1), n])


def run_curved(contact: CurvedContact, overrides: Mapping[str, float] | None = None,
               progress: Callable[[str], None] | None = None, laws: Mapping | None = None):
    """Fracture a curved pane; the result's ``pattern`` is in chart coordinates, ``layout`` lifts it.

    The glass type picks the layout, as on flat panes: annealed, heat-strengthened and brittle polymer glass
    take the radial / concentric pattern in the impact's geodesic polar chart; tempered glass dices over the
    whole surface (:mod:`.curved_dicing`); a laminate breaks ply by ply on each ply's offset surface
    (:mod:`.curved_laminate`); chemically strengthened glass fragments over the whole surface with the flat
    pane's exponential areas (:mod:`.curved_chemical`); a ductile polymer stays whole. Annealed glass adds its
    comminution zone round the impact (:mod:`.curved_radial`). The breaking threshold is that of a flat plate
    of the same glass and thickness.
    """
    from .laminate import empty_shards, ply_thickness
    from .pattern import CrackPattern
    from .pipeline import DUCTILE_NOTE, FractureResult, _holds, predicted_shards, seed_of

    say = progress or (lambda _msg: None)
    t0 = time.perf_counter()
    contact.validate()
    pane = contact.pane
    material = pane.material
    h = pane.thickness
    surface, source, offset = insert_point(pane.surface, np.asarray(contact.point, float))
    if abs(offset) > MAX_OFFSET_THICKNESSES * h + 1e-9:
        raise FractureError(f"contact point is {abs(offset):.4g} m off the pane's mid-surface "
                            f"(accepted: at most {MAX_OFFSET_THICKNESSES * h:.4g} m, one thickness)")
    layout_chart = chart(surface, source)
    normal = layout_chart.normals[source]
    frame = local_frame(normal)
    velocity = frame @ np.asarray(contact.velocity, float)
    if abs(float(velocity[2])) <= 0.0:
        raise FractureError(f"contact velocity = {np.asarray(contact.velocity).tolist()} m/s has no component "
                            "along the pane normal at the impact")
    side = 1.0 if offset >= 0 else -1.0
    impact = layout_chart.uv[source]
    ring = shapely.get_coordinates(layout_chart.polygon.exterior)
    reach = float(np.max(np.linalg.norm(ring - impact, axis=1)))
    plies = int(material.plies)
    h_break = ply_thickness(material, h) if plies > 1 else h
    flat = None                                 # the whole pane's chart, when cracks must walk past the log map's
    areas = surface.triangle_areas()
    left_out = float(areas[~layout_chart.inside].sum()) / float(areas.sum())
    if left_out >= CARRY_MIN_SHARE:
        try:
            flat = whole(surface, source, pane.id)
            reach = max(reach, geodesic_pattern.reach(surface, source))
        except FractureError:                   # neither disc-like nor a tube (two rims, say, or a handle)
            flat = None
    params = derive(material, h_break, velocity, contact.impactor_mass, contact.impactor_radius, reach,
                    pane.framed, overrides, pane_area=pane.surface.area(), bending_thickness=h_break * plies, laws=laws)
    kind = params.glass_type
    notes = list(params.extrapolated)
    solid_volume = _solid_volume(pane, surface, layout_chart.normals)
    hold = _holds(params, velocity)
    if not hold and kind == GlassType.POLYMER_DUCTILE:
        hold = DUCTILE_NOTE.format(name=material.name, elong=material.elongation_at_break, limit=DUCTILE_ELONGATION)
    if hold:
        say(hold)
        empty = CrackPattern([], np.zeros(0, np.uint8), impact, headings=np.zeros(0))
        seconds = {"derive": time.perf_counter() - t0, "pattern": 0.0, "fracture": 0.0}
        return FractureResult(params, empty, empty_shards(), seconds, reason=hold, patterns=[empty], notes=notes,
                              layout=CurvedLayout(layout_chart, side, solid_volume), release_time=np.zeros(0))
    limit = params["max_shards"]
    if kind == GlassType.TEMPERED:
        estimate = dicing.intensity(params["n50"]) * surface.area() * plies
        if estimate > limit:
            raise FractureError(f"predicted {estimate:.0f} shards (tempered, n50 = {params['n50']:.4g} over "
                                f"{surface.area():.4g} m^2 of surface) exceed max_shards = {int(limit)}")
    elif kind == GlassType.CHEMICALLY_STRENGTHENED and plies == 1:
        estimate = surface.area() / params["fragment_area"]
        if estimate > limit:
            raise FractureError(f"predicted {estimate:.0f} shards (chemically strengthened, fragment_area = "
                                f"{params['fragment_area']:.4g} m^2 over {surface.area():.4g} m^2 of surface) "
                                f"exceed max_shards = {int(limit)}")
    else:
        estimate = predicted_shards(params) * plies
        if estimate > limit:
            raise FractureError(f"predicted {estimate:.0f} shards ({int(params['radials'])} radials x "
                                f"{int(params['concentrics'])} concentrics{f' x {plies} plies' if plies > 1 else ''})"
                                f" exceed max_shards = {int(limit)}")
    t1 = time.perf_counter()
    seed = seed_of(contact)
    rho = material.density
    report = None
    if plies > 1:
        say(f"laminated curved pane: {plies} plies")
        layouts, ply_z, sheet_z, ply_notes = curved_laminate.lay_out(pane.surface, surface.vertices[source], normal,
                                                                     params.values, seed, material, h, side, pane.id,
                                                                     flat.cut if flat is not None else None)
        t2 = time.perf_counter()
        parts = [lay.build_shards(rho) for lay in layouts]
        for i, (lay, part) in enumerate(zip(layouts, parts)):
            expected = pane_volume(lay.surface, lay.log_chart.normals, lay.thickness)
            if not math.isclose(float(part.volume.sum()), expected, rel_tol=1e-4):
                raise FractureError(f"internal: ply {i} shard volumes {part.volume.sum():.9g} m^3 do not fill the "
                                    f"ply ({expected:.9g} m^3)")
        energy = 0.5 * contact.impactor_mass * float(velocity[2]) ** 2
        report = curved_laminate.report(layouts, parts, surface, layout_chart.normals, layout_chart, material, ply_z,
                                        sheet_z, contact.impactor_radius, energy, params["interlayer_tear_energy"],
                                        ply_notes, flat if flat is not None and flat.seam is not None else None)
        notes += report.notes
        shards = concat_shards(parts)
        patterns = [lay.pattern for lay in layouts]
        cracks = patterns[0]
        release = np.concatenate([np.r_[lay.release_time, np.zeros(len(part) - len(lay.release_time))]
                                  for lay, part in zip(layouts, parts)])
        layout = CurvedLayout(layouts[0].chart, side, solid_volume, ply_charts=[lay.chart for lay in layouts])
        check_volume = None
    elif kind == GlassType.TEMPERED:
        rng = np.random.default_rng(np.random.SeedSequence(seed).spawn(4)[3])
        diced = curved_dicing.dice(surface, source, layout_chart, params.values, rng, pane.id)
        say(f"tempered curved pane: {diced.seeds} fragment seeds")
        t2 = time.perf_counter()
        shards, shard_of = shards_on_surface(diced.chart, diced.faces, h, rho, pane.solid, groups=diced.groups,
                                             return_faces=True)
        cracks = CrackPattern([], np.zeros(0, np.uint8), diced.chart.uv[source], headings=np.zeros(0))
        patterns = [cracks]
        release = np.full(len(shards), np.inf)
        np.minimum.at(release, shard_of, diced.release_time)     # a cell sewn across a seam: its first face's
        layout = CurvedLayout(diced.chart, side, solid_volume)
        check_volume = solid_volume
    elif kind == GlassType.CHEMICALLY_STRENGTHENED:
        rng = np.random.default_rng(np.random.SeedSequence(seed).spawn(4)[3])
        frag = curved_chemical.fragment(layout_chart, flat, params["fragment_area"], params["min_shard_area"], rng,
                                        pane.id)
        say(f"chemically strengthened curved pane: {len(frag.faces)} fragments")
        notes += frag.notes
        t2 = time.perf_counter()
        shards = shards_on_surface(frag.chart, frag.faces, h, rho, pane.solid, groups=frag.groups)
        cracks = CrackPattern([], np.zeros(0, np.uint8), frag.chart.uv[source], headings=np.zeros(0))
        patterns = [cracks]
        release = np.zeros(len(shards))
        layout = CurvedLayout(frag.chart, side, solid_volume)
        check_volume = solid_volume
    else:
        carried = "cracks carried past the log map's chart" if flat is not None else "curved pane"
        say(f"derived: {int(params['radials'])} radials, {int(params['concentrics'])} concentrics ({carried})")
        if flat is None and 0.0 < left_out < CARRY_MIN_SHARE:
            notes.append(f"cracks stop at the cut locus of the impact's geodesic polar chart, which leaves out "
                         f"{100 * left_out:.2g} % of the glass (under {100 * CARRY_MIN_SHARE:g} %: not carried past)")
        elif flat is None and left_out > 0.0:
            notes.append("cracks stop at the cut locus: the pane has no single flat chart (it is neither disc-like "
                         "nor a tube open at both ends), so they are laid out in the impact's geodesic polar chart "
                         "only")
        edge = float(np.sqrt(np.median(surface.triangle_areas())))
        radial = curved_radial.lay_out(layout_chart, flat, reach, params.values, seed, CARRY_SPACING * edge)
        t2 = time.perf_counter()
        shards = shards_on_surface(radial.chart, radial.faces, h, rho, pane.solid, join_seam=True)
        cracks = radial.cracks
        patterns = [cracks]
        release = np.zeros(len(shards))
        layout = CurvedLayout(radial.chart, side, solid_volume, polar=radial.polar, carried_from=radial.carried_from)
        check_volume = solid_volume
    t3 = time.perf_counter()
    if len(shards) > limit:
        raise FractureError(f"fracture made {len(shards)} shards, over max_shards = {int(limit)}")
    if check_volume is not None and not math.isclose(float(shards.volume.sum()), check_volume, rel_tol=1e-4):
        raise FractureError(f"internal: shard volumes {shards.volume.sum():.9g} m^3 do not fill the pane "
                            f"({check_volume:.9g} m^3)")
    say(f"fracture: {len(shards)} shards (curved pane)")
    return FractureResult(params, cracks, shards, {"derive": t1 - t0, "pattern": t2 - t1, "fracture": t3 - t2},
                          patterns=patterns, laminate=report, notes=notes, layout=layout, release_time=release)


def _solid_volume(pane: CurvedPane, surface: Surface, normals: np.ndarray) -> float:
    return pane.solid.volume if pane.solid is not None else pane_volume(surface, normals, pane.thickness)
