"""The fracture of a curved (mesh) pane: the flat pattern laid out in the surface's geodesic polar chart.

The glass type picks what is laid out (:func:`run_curved`): the radial pattern below, tempered dicing over
the whole surface (:mod:`.curved_dicing`), or one layout per ply of a laminate (:mod:`.curved_laminate`).
Every layout is cells as polygons in a chart of the surface; :func:`shards_on_surface` turns them into solids.

1. The impact becomes a vertex of the mid-surface mesh; the log map around it gives the chart
   (:mod:`.chart`): 2-D coordinates whose radius is the geodesic distance from the impact.
2. The flat pipeline's pattern (:func:`.pattern.pattern`) and face split run unchanged in the chart, with
   the parameters derived for the pane's material, thickness and geodesic reach: the cracks' spacing,
   lengths and angles at the impact are those of a flat pane of the same glass.
3. Each face is overlaid with the chart triangles, so every cap piece lies in one mesh triangle, where
   the map back to the surface is affine: the shard caps lie exactly on the glass's two faces.
4. Each face becomes a curved prism (:mod:`.solid`): caps at +-h/2 along the interpolated normal, walls
   through the thickness. The surface beyond the chart (past the cut locus) is one shard per connected
   piece, its cap sewn to the chart's shards along their common edge.
"""

from __future__ import annotations

import dataclasses
import math
import time
from typing import Callable, Mapping

import mapbox_earcut
import numpy as np
import shapely
from glass_fracture_api.materials import Material

from . import curved_dicing, curved_laminate, dicing, geodesic_pattern, seam
from .chart import Chart, _component, _triangle_adjacency, chart, insert_point
from .errors import FractureError
from .faces import merge_slivers, split
from .flatten import whole
from .glass_type import DUCTILE_ELONGATION, GlassType
from .laminate import concat_shards
from .model import check_impactor
from .parameters import derive
from .pattern import pattern
from .shards import Shards
from .cut import shards as cut_shards
from .solid import build
from .surface import PaneSolid, Surface

#: How far off the mid-surface (in thicknesses) a contact point may lie.
MAX_OFFSET_THICKNESSES = 1.0
#: Cracks carried past the log map's chart are densified to this many mesh edges before the exponential map.
CARRY_SPACING = 0.25
#: Cracks are carried past the log map's chart only when the glass it leaves out is at least this share of the
#: pane: a strongly curved window's log map leaves out a few corner triangles (0.16 % of the benchmark window),
#: where cracks stop a few centimetres short, while carrying costs the whole pane's flattening and a geodesic
#: trace per crack point (8x the flat pane's time on that window instead of 3x).
CARRY_MIN_SHARE = 0.01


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
    ply_charts: list | None = None  # laminates: each ply's geodesic polar chart (its pattern's coordinates)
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
    (:mod:`.curved_laminate`); a ductile polymer stays whole. Chemically strengthened glass still takes the
    radial pattern here (said in the notes). The breaking threshold is that of a flat plate of the same
    glass and thickness.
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
    if plies == 1 and left_out >= CARRY_MIN_SHARE:
        try:
            flat = whole(surface, source, pane.id)
            reach = max(reach, geodesic_pattern.reach(surface, source))
        except FractureError:                   # not disc-like (a tube open at both ends): cracks stop at the cut locus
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
    else:
        estimate = predicted_shards(params) * plies
        if estimate > limit:
            raise FractureError(f"predicted {estimate:.0f} shards ({int(params['radials'])} radials x "
                                f"{int(params['concentrics'])} concentrics{f' x {plies} plies' if plies > 1 else ''})"
                                f" exceed max_shards = {int(limit)}")
    if kind == GlassType.CHEMICALLY_STRENGTHENED:
        notes.append("chemically strengthened glass on a curved pane: radial pattern used (its fragment "
                     "tessellation is not laid out on surfaces yet)")
    t1 = time.perf_counter()
    seed = seed_of(contact)
    rho = material.density
    report = None
    if plies > 1:
        say(f"laminated curved pane: {plies} plies")
        layouts, ply_z, sheet_z, ply_notes = curved_laminate.lay_out(pane.surface, surface.vertices[source], normal,
                                                                     params.values, seed, material, h, side, pane.id)
        t2 = time.perf_counter()
        parts = [shards_on_surface(lay.chart, lay.faces, lay.thickness, rho) for lay in layouts]
        for i, (lay, part) in enumerate(zip(layouts, parts)):
            expected = pane_volume(lay.surface, lay.log_chart.normals, lay.thickness)
            if not math.isclose(float(part.volume.sum()), expected, rel_tol=1e-4):
                raise FractureError(f"internal: ply {i} shard volumes {part.volume.sum():.9g} m^3 do not fill the "
                                    f"ply ({expected:.9g} m^3)")
        energy = 0.5 * contact.impactor_mass * float(velocity[2]) ** 2
        report = curved_laminate.report(layouts, parts, surface, layout_chart.normals, layout_chart, material, ply_z,
                                        sheet_z, contact.impactor_radius, energy, params["interlayer_tear_energy"],
                                        ply_notes)
        notes += report.notes
        shards = concat_shards(parts)
        patterns = [lay.pattern for lay in layouts]
        cracks = patterns[0]
        release = np.concatenate([np.r_[lay.release_time, np.zeros(len(part) - len(lay.release_time))]
                                  for lay, part in zip(layouts, parts)])
        layout = CurvedLayout(layouts[0].log_chart, side, solid_volume, ply_charts=[lay.log_chart for lay in layouts])
        check_volume = None
    elif kind == GlassType.TEMPERED:
        rng = np.random.default_rng(np.random.SeedSequence(seed).spawn(4)[3])
        diced = curved_dicing.dice(surface, source, layout_chart, params.values, rng, pane.id)
        say(f"tempered curved pane: {diced.seeds} fragment seeds")
        t2 = time.perf_counter()
        shards = shards_on_surface(diced.chart, diced.faces, h, rho, pane.solid)
        cracks = CrackPattern([], np.zeros(0, np.uint8), diced.chart.uv[source], headings=np.zeros(0))
        patterns = [cracks]
        release = diced.release_time
        layout = CurvedLayout(diced.chart, side, solid_volume)
        check_volume = solid_volume
    elif flat is not None and kind != GlassType.TEMPERED:
        say(f"derived: {int(params['radials'])} radials, {int(params['concentrics'])} concentrics (curved pane, "
            "cracks carried past the log map's chart)")
        polar = pattern(geodesic_pattern.domain(layout_chart, reach), impact, params.values, seed)
        edge = float(np.sqrt(np.median(surface.triangle_areas())))
        cracks, carried_from = geodesic_pattern.carry(polar, layout_chart, flat, CARRY_SPACING * edge)
        t2 = time.perf_counter()
        scale = float(np.median(curved_dicing._uv_area(flat) / surface.triangle_areas()))
        faces = merge_slivers(split(flat.polygon, cracks), params["min_shard_area"] * scale)
        shards = shards_on_surface(flat, faces, h, rho, pane.solid, join_seam=True)
        patterns = [cracks]
        release = np.zeros(len(shards))
        layout = CurvedLayout(flat, side, solid_volume, polar=polar, carried_from=carried_from)
        check_volume = solid_volume
    else:
        say(f"derived: {int(params['radials'])} radials, {int(params['concentrics'])} concentrics (curved pane)")
        if 0.0 < left_out < CARRY_MIN_SHARE:
            notes.append(f"cracks stop at the cut locus of the impact's geodesic polar chart, which leaves out "
                         f"{100 * left_out:.2g} % of the glass (under {100 * CARRY_MIN_SHARE:g} %: not carried past)")
        elif left_out > 0.0:
            notes.append("cracks stop at the cut locus: the pane has no single flat chart (it is not disc-like, "
                         "such as a tube open at both ends), so they are laid out in the impact's geodesic polar "
                         "chart only")
        cracks = pattern(layout_chart.polygon, impact, params.values, seed)
        t2 = time.perf_counter()
        faces = merge_slivers(split(layout_chart.polygon, cracks), params["min_shard_area"])
        shards = shards_on_surface(layout_chart, faces, h, rho, pane.solid)
        patterns = [cracks]
        release = np.zeros(len(shards))
        layout = CurvedLayout(layout_chart, side, solid_volume)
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


def pane_volume(surface: Surface, normals: np.ndarray, thickness: float) -> float:
    """Volume (m^3) of the whole pane solid: both faces and the rim wall."""
    owner = np.zeros(len(surface.triangles), np.int64)
    shards = build(surface.vertices, normals, thickness, surface.triangles, owner, 1,
                   lambda a, b: np.ones(len(a), bool), 1.0)
    return float(shards.volume[0])


def _solid_volume(pane: CurvedPane, surface: Surface, normals: np.ndarray) -> float:
    return pane.solid.volume if pane.solid is not None else pane_volume(surface, normals, pane.thickness)


def shards_on_surface(layout: Chart, faces: np.ndarray, thickness: float, density: float,
                      solid: PaneSolid | None = None, join_seam: bool = False) -> Shards:
    """The curved prisms of chart ``faces`` (oriented polygons in uv, m), plus the surface beyond the chart.

    On a chart cut open along a seam, ``join_seam``: the faces either side of it are one shard where they meet
    (:func:`.seam.join`; for cracks carried across it), else the seam is a crack (the shards follow the faces).
    """
    # -- overlay: node the faces' outlines with the chart triangles' edges, then polygonize the pieces
    lines = np.concatenate([_unique_segments(faces), _interior_edges(layout)])
    pieces = shapely.get_parts(shapely.polygonize(shapely.get_parts(shapely.union_all(lines))))
    probe = shapely.point_on_surface(pieces)
    face_tree = shapely.STRtree(faces)
    p_idx, f_idx = face_tree.query(probe, predicate="within")
    piece_face = np.full(len(pieces), -1, np.int64)
    piece_face[p_idx] = f_idx
    keep = piece_face >= 0
    pieces, probe, piece_face = pieces[keep], probe[keep], piece_face[keep]
    piece_tri = layout.locate(shapely.get_coordinates(probe))
    # -- piece rings: global vertices by exact chart coordinates
    rings, ring_piece = shapely.get_rings(pieces, return_index=True)
    xy, ring_of = shapely.get_coordinates(rings, return_index=True)
    last = np.r_[ring_of[1:] != ring_of[:-1], True]
    xy, ring_of = xy[~last], ring_of[~last]
    uniq, gid, _count = _unique_rows(xy)
    vertex_tri = np.empty(len(uniq), np.int64)
    vertex_tri[gid] = piece_tri[ring_piece[ring_of]]
    points, normals = layout.lift(uniq, vertex_tri)
    # -- cap triangles: a fan for every convex one-ring piece (most of them), earcut for the rest
    ring_counts = np.bincount(ring_of, minlength=len(rings))
    ring_end = np.cumsum(ring_counts)
    piece_ring_bounds = np.searchsorted(ring_piece, np.arange(len(pieces) + 1))
    xy_c = np.ascontiguousarray(xy)
    local, tri_piece = _cap_triangles(xy_c, ring_counts, ring_end, piece_ring_bounds)
    # a fan or an earcut call winds all its triangles alike: the sign of a piece's summed area is robust where a
    # near-degenerate triangle's own sign is not
    a, b, c = xy_c[local[:, 0]], xy_c[local[:, 1]], xy_c[local[:, 2]]
    signed = (b[:, 0] - a[:, 0]) * (c[:, 1] - a[:, 1]) - (b[:, 1] - a[:, 1]) * (c[:, 0] - a[:, 0])
    flip = (np.bincount(tri_piece, weights=signed, minlength=len(pieces)) < 0)[tri_piece]
    local[flip] = local[flip][:, ::-1]
    cap = gid[local]
    owner = piece_face[tri_piece]
    cap_tri = piece_tri[tri_piece]                      # the mesh triangle each cap triangle lies in
    n_faces = len(faces)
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
        if join_seam:
            owner, n_faces, keep = seam.join(cap, owner, g_points, seam_3d, n_faces + extra_shards)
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
    return cut_shards(g_points, g_normals, thickness, cap, owner, n_faces + extra_shards, rim_edge, density, solid,
                      exact)


def _cap_triangles(xy: np.ndarray, ring_counts: np.ndarray, ring_end: np.ndarray, piece_ring_bounds: np.ndarray):
    """Triangles (local vertex ids into ``xy``) of every piece, and their piece: rings packed in ``xy``.

    A piece of one convex ring (every turn of one sign, to rounding) is fanned from its sharpest corner,
    in numpy; earcut takes the others, one polygon at a time. Windings are not settled here.
    """
    n_pieces = len(piece_ring_bounds) - 1
    ring_start = ring_end - ring_counts
    ring_id = np.repeat(np.arange(len(ring_counts)), ring_counts)
    pos = np.arange(len(xy)) - ring_start[ring_id]
    nxt = np.where(pos + 1 == ring_counts[ring_id], ring_start[ring_id], np.arange(len(xy)) + 1)
    prv = np.where(pos == 0, ring_end[ring_id] - 1, np.arange(len(xy)) - 1)
    e0, e1 = xy - xy[prv], xy[nxt] - xy
    cross = e0[:, 0] * e1[:, 1] - e0[:, 1] * e1[:, 0]
    sine = cross / np.maximum(np.linalg.norm(e0, axis=1) * np.linalg.norm(e1, axis=1), 1e-300)
    ring_piece = np.repeat(np.arange(n_pieces), np.diff(piece_ring_bounds))
    one_ring = np.diff(piece_ring_bounds) == 1
    # winding of the ring: sign of its summed cross; convex means no turn against it
    turn = np.bincount(ring_id, weights=cross, minlength=len(ring_counts))
    against = np.bincount(ring_id, weights=(sine * np.sign(turn)[ring_id]) < -1e-12, minlength=len(ring_counts))
    convex_ring = (against == 0) & (ring_counts >= 3)
    fan_piece = one_ring & convex_ring[piece_ring_bounds[:-1].clip(max=len(ring_counts) - 1)]
    fan_ring = piece_ring_bounds[:-1][fan_piece]
    # the fan's apex: the sharpest corner (largest |sine|) of each ring
    order = np.lexsort((-np.abs(sine), ring_id))
    first = np.searchsorted(ring_id[order], np.arange(len(ring_counts)))
    apex = pos[order[np.minimum(first, len(order) - 1)]]
    n = ring_counts[fan_ring]
    tri_ring = np.repeat(fan_ring, n - 2)
    k = np.arange(len(tri_ring)) - np.repeat(np.cumsum(n - 2) - (n - 2), n - 2) + 1
    nr, st, ap = ring_counts[tri_ring], ring_start[tri_ring], apex[tri_ring]
    fan = np.stack([st + ap, st + (ap + k) % nr, st + (ap + k + 1) % nr], axis=1)
    caps, owners = [fan], [ring_piece[tri_ring]]
    rest = np.nonzero(~fan_piece)[0]
    bounds, ends, starts = piece_ring_bounds.tolist(), ring_end.tolist(), ring_start.tolist()
    one = {}                                    # the ring-end array of a one-ring polygon of n vertices
    triangulate = mapbox_earcut.triangulate_float64
    cut, bases = [], []
    for p in rest.tolist():
        r0, r1 = bounds[p], bounds[p + 1]
        base, end = starts[r0], ends[r1 - 1]
        if r1 - r0 == 1:
            rel = one.get(end - base)
            if rel is None:
                rel = one[end - base] = np.array([end - base], np.uint32)
        else:
            rel = np.array(ends[r0:r1], np.uint32) - np.uint32(base)
        cut.append(triangulate(xy[base:end], rel))
        bases.append(base)
    if cut:
        counts = np.array([len(c) for c in cut], np.int64) // 3
        caps.append(np.concatenate(cut).astype(np.int64).reshape(-1, 3) + np.repeat(bases, counts)[:, None])
        owners.append(np.repeat(rest, counts))
    return np.concatenate(caps), np.concatenate(owners)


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
    remaining = outside.copy()
    owner_of_tri = np.full(len(tris), -1, np.int64)
    n_new = 0
    while remaining.any():
        seed = np.nonzero(remaining)[0][:1]
        comp = _component(adjacency, remaining, seed)
        owner_of_tri[comp] = first_shard + n_new
        remaining &= ~comp
        n_new += 1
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
            caps.append(_ccw(plane, local.reshape(-1, 3), ring[local].reshape(-1, 3)))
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


def _interior_edges(layout: Chart) -> np.ndarray:
    """The chart triangles' edges inside the chart, as 2-point linestrings in uv.

    The chart's own outline is left to the faces' outlines: a crack's end noded onto it lies on it only to
    rounding, and a second copy of the outline would cut a zero-width sliver there.
    """
    tris = layout.surface.triangles[layout.inside]
    edges = np.sort(np.concatenate([tris[:, [0, 1]], tris[:, [1, 2]], tris[:, [2, 0]]]), axis=1)
    uniq, _inverse, count = _unique_rows(edges)
    inner = uniq[count == 2]
    return shapely.linestrings(layout.uv[inner])


def _unique_segments(faces: np.ndarray) -> np.ndarray:
    """Every edge of the faces' rings once (a shared edge is in two faces), as 2-point linestrings."""
    rings = shapely.get_rings(faces)
    xy, ring_of = shapely.get_coordinates(rings, return_index=True)
    same = ring_of[1:] == ring_of[:-1]
    seg = np.stack([xy[:-1][same], xy[1:][same]], axis=1)                # (S, 2, 2)
    swap = (seg[:, 0, 0] > seg[:, 1, 0]) | ((seg[:, 0, 0] == seg[:, 1, 0]) & (seg[:, 0, 1] > seg[:, 1, 1]))
    seg[swap] = seg[swap][:, ::-1]
    seg = _unique_rows(seg.reshape(-1, 4))[0].reshape(-1, 2, 2)
    return shapely.linestrings(seg)


def _unique_rows(rows: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``np.unique(rows, axis=0, return_inverse=True, return_counts=True)`` (lexicographic order), by one lexsort."""
    if len(rows) == 0:
        return rows[:0], np.zeros(0, np.int64), np.zeros(0, np.int64)
    order = np.lexsort(rows.T[::-1])
    ordered = rows[order]
    new = np.r_[True, np.any(ordered[1:] != ordered[:-1], axis=1)]
    group = np.cumsum(new) - 1
    inverse = np.empty(len(rows), np.int64)
    inverse[order] = group
    return ordered[new], inverse, np.bincount(group)


def _ccw(xy: np.ndarray, local: np.ndarray, ids: np.ndarray) -> np.ndarray:
    """``ids`` of one earcut call, all flipped if counter-clockwise is not their winding in ``xy``.

    Earcut winds every triangle of a call the same way; the sign of their summed area is robust where a
    near-degenerate triangle's own sign is not.
    """
    a, b, c = xy[local[:, 0]], xy[local[:, 1]], xy[local[:, 2]]
    area = ((b[:, 0] - a[:, 0]) * (c[:, 1] - a[:, 1]) - (b[:, 1] - a[:, 1]) * (c[:, 0] - a[:, 0])).sum()
    return ids if area >= 0 else ids[:, ::-1]


def _find_rows(table: np.ndarray, rows: np.ndarray) -> np.ndarray:
    """Index of each of ``rows`` in the lexicographically sorted unique ``table`` (exact match)."""
    view = np.ascontiguousarray(table).view([("x", float), ("y", float)]).ravel()
    keys = np.ascontiguousarray(rows).view([("x", float), ("y", float)]).ravel()
    pos = np.searchsorted(view, keys)
    pos = np.minimum(pos, len(view) - 1)
    if np.any(view[pos] != keys):
        raise FractureError("internal: a chart-edge vertex is missing from the shard vertices")
    return pos
