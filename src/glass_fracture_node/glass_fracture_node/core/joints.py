"""The interlayer's joints: which shards of a broken laminate the sheet ties, where, how stiffly and how strongly.

Computed once here, sent in the ShardArray (``joint_*``), so that any simulator holds the pane together the
same way (pane frame, SI units). Model (stated, with its physical basis):

* A broken laminate is a membrane: the glass fragments are stiff, the interlayer sheet between the plies is
  soft in bending but carries tension (Stevels & D'Haene, Challenging Glass 7, 2020: PVB shear modulus 1 to
  400 MPa over the temperatures and load durations of buildings). Each joint passes a force, no moment, at a
  pivot on the sheet's mid-plane.
* **Overlap joints** (across a sheet): a shard is tied to every shard of the other ply that it overlaps, at
  the centroid of their bonded overlap A. The sheet between them shears: stiffness G A / t_i (Hooke in shear,
  G the interlayer's shear modulus, t_i its thickness).
* **Crack bridges** (within a ply): concentric cracks of both plies lie at the same radii, so overlaps alone
  can leave a ring of fragments untied from the rest. There the sheet's strip over the crack ties neighbouring
  fragments of one ply at the crack's middle, as many bridges as it takes to tie every group in (the strongest
  first, a maximum spanning forest; every bridge as well would stiffen the sheet where nothing needs it). The
  strip of crack length L stretches over its free (debonded) length l_d: stiffness E t_i L / l_d with
  E = 3 G (an incompressible rubber) and l_d = :data:`FREE_LENGTH_PLIES` glass ply thicknesses (heuristic:
  the glass debonds from the sheet for about its own thickness either side of a crack, as round the impact).
* **Bending**: a joint also resists the two shards turning against each other. An overlap is glued over its
  area: twisting it shears the sheet, G J / t_i with J = A^2 / (2 pi) (the polar moment of a disc of area A).
  A bridge is a hinge along its crack: the glass turns about its bearing edge and the strip, a ply thickness
  h away, stretches: k h^2 with k the strip's stiffness.
* **Strength**: the strip that carries a joint's force fails in tension at sigma_t t_i w, with w = sqrt(A)
  for an overlap and w = L for a bridge. **Stretch limit**: the sheet breaks at its elongation at break
  eps_b over the length that stretches: eps_b t_i for an overlap (shear strain), eps_b l_d for a bridge.
* A **torn** sheet (interlayer_intact false) has a hole: shards whose outline comes within
  :data:`TEAR_BAND` ply thicknesses of it have no joints (free); the rest of the sheet holds. Shards with no
  bonded area (inside the debonded disc round the impact) are free.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import shapely
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components

#: Pa: the interlayer's shear modulus when the material gives none: PVB at room temperature over seconds,
#: the soft end of the 1-400 MPa of Stevels & D'Haene (Challenging Glass 7, 2020) (a broken pane hangs).
PVB_SHEAR_MODULUS = 1.0e6
#: Pa: PVB tensile strength used when the material gives none (ASTM D638 value of config/materials.yaml's PVB)
PVB_TENSILE_STRENGTH = 2.81e7
#: 1: PVB elongation at break when the material gives none (config/materials.yaml, ASTM D412)
PVB_ELONGATION = 2.75
#: A crack bridge's free (debonded) length in glass ply thicknesses (heuristic, module doc).
FREE_LENGTH_PLIES = 1.0
#: Shards within this many ply thicknesses of a tear's hole are free (the glass debonds round a tear).
TEAR_BAND = 1.0
#: m: shards of one ply whose outlines lie closer than this are neighbours across a crack
NEIGHBOUR_GAP = 2e-4
#: m^2: overlaps smaller than this carry no joint (rounding slivers along shared crack lines)
MIN_OVERLAP = 1e-8


@dataclasses.dataclass
class Joints:
    """Joints of the interlayer between shards (pane frame, SI units); one row per joint."""

    a: np.ndarray                 # (m,) int64, shard on the near side (the lower ply index)
    b: np.ndarray                 # (m,) int64, shard on the far side (or the same ply's neighbour)
    pivot: np.ndarray             # (m, 3) m, on the sheet's mid-plane
    area: np.ndarray              # (m,) m^2, bonded overlap (a bridge: crack length x sheet thickness)
    strength: np.ndarray          # (m,) N, force at which the strip tears
    stiffness: np.ndarray         # (m,) N/m, force per metre the pivot's two ends move apart
    stretch_limit: np.ndarray     # (m,) m, the ends' separation at which the sheet breaks
    bending: np.ndarray           # (m,) N m/rad, moment per radian the two shards turn against each other

    def __len__(self) -> int:
        return len(self.a)


def no_joints() -> Joints:
    z = np.zeros(0)
    return Joints(np.zeros(0, np.int64), np.zeros(0, np.int64), np.zeros((0, 3)), z, z, z, z, z)


def _pairs_centroids(first: np.ndarray, second: np.ndarray, cut, weight: np.ndarray, n: int):
    """Per distinct (first, second) shard pair: the pair, the summed weight and the weighted centroid of ``cut``."""
    centre = shapely.get_coordinates(shapely.centroid(cut))
    pairs, inverse = np.unique(first * n + second, return_inverse=True)
    total = np.bincount(inverse, weight)
    cx = np.bincount(inverse, weight * centre[:, 0]) / total
    cy = np.bincount(inverse, weight * centre[:, 1]) / total
    return pairs // n, pairs % n, total, cx, cy


def joints(polygons: np.ndarray, ply: np.ndarray, ply_z: np.ndarray, sheet_z: np.ndarray, sheet_thickness: float,
           bond_shard: np.ndarray, bond_sheet: np.ndarray, bond_area: np.ndarray, intact: bool = True,
           hole: np.ndarray | None = None, tensile_strength: float = 0.0, shear_modulus: float = 0.0,
           elongation: float = 0.0, neighbours: tuple | None = None) -> Joints:
    """The joints of a broken laminate (module doc).

    ``polygons`` (n,) the shards' faces in the pane plane (m); ``ply`` (n,) their plies; ``ply_z`` (plies, 2)
    and ``sheet_z`` (sheets, 2) z ranges (m); the bonds (shard, sheet, area m^2) as in the ShardArray;
    ``hole`` (k, 2) the tear's ring (m). Material values 0 take the PVB defaults of this module.
    ``neighbours``: more shards of one ply across a crack that their polygons do not show (a curved pane's chart
    cut open along a seam that is a crack: the two sides lie apart in the chart), as (a, b, crack length m, x, y
    of the crack's middle).
    """
    n = len(polygons)
    if n == 0 or not len(sheet_z) or not len(bond_shard):
        return no_joints()
    sigma = tensile_strength if tensile_strength > 0.0 else PVB_TENSILE_STRENGTH
    g = shear_modulus if shear_modulus > 0.0 else PVB_SHEAR_MODULUS
    eps = elongation if elongation > 0.0 else PVB_ELONGATION
    t_i = float(sheet_thickness)
    h = float(np.min(np.diff(ply_z, axis=1))) if len(ply_z) else 0.0
    ply = np.asarray(ply, np.int64)
    polys = np.asarray(polygons, dtype=object)
    area = shapely.area(polys)
    # the share of each shard's face bonded to each sheet (the rest lies in the debonded disc)
    share = np.zeros((n, len(sheet_z)))
    np.add.at(share, (np.asarray(bond_shard, np.int64), np.asarray(bond_sheet, np.int64)), bond_area)
    share = np.clip(share / np.maximum(area, 1e-300)[:, None], 0.0, 1.0)
    free = np.zeros(n, bool)
    if not intact and hole is not None and len(hole) >= 3:
        free = shapely.intersects(polys, shapely.Polygon(hole).buffer(TEAR_BAND * h))
    out = []
    # shards' polygons part by part (a curved pane's shard over a seam is two polygons far apart in its chart)
    parts, owner = shapely.get_parts(polys, return_index=True)
    for sheet, (z0, z1) in enumerate(sheet_z):
        ia = np.nonzero(((ply == sheet) & (share[:, sheet] > 0) & ~free)[owner])[0]
        ib = np.nonzero(((ply == sheet + 1) & (share[:, sheet] > 0) & ~free)[owner])[0]
        if not len(ia) or not len(ib):
            continue
        qa, qb = shapely.STRtree(parts[ib]).query(parts[ia], predicate="intersects")
        pa, pb = owner[ia[qa]], owner[ib[qb]]
        cut = shapely.intersection(parts[ia[qa]], parts[ib[qb]])
        a_cut = shapely.area(cut)
        keep = a_cut > MIN_OVERLAP
        a_idx, b_idx, total, cx, cy = _pairs_centroids(pa[keep], pb[keep], cut[keep], a_cut[keep], n)
        bonded = total * np.minimum(share[a_idx, sheet], share[b_idx, sheet])
        ok = bonded > MIN_OVERLAP
        a_ok = bonded[ok]
        out.append(Joints(a_idx[ok], b_idx[ok], np.column_stack([cx, cy, np.full(len(cx), 0.5 * (z0 + z1))])[ok],
                          a_ok, sigma * t_i * np.sqrt(a_ok), g * a_ok / t_i, np.full(len(a_ok), eps * t_i),
                          g * a_ok * a_ok / (2.0 * np.pi * t_i)))
    cross = sum(len(j) for j in out)
    out += _bridges(polys, ply, share, free, sheet_z, t_i, h, sigma, g, eps, neighbours)
    if not out:
        return no_joints()
    every = Joints(*(np.concatenate([getattr(j, f.name) for j in out]) for f in dataclasses.fields(Joints)))
    # every overlap across the sheet, and a crack bridge only where it ties in a group that overlaps nothing else
    first = every.strength + np.where(np.arange(len(every)) < cross, every.strength.max() + 1.0, 0.0)
    return select(every, np.union1d(np.arange(cross), spanning_tree(every.a, every.b, first, n)))


def select(found: Joints, keep: np.ndarray) -> Joints:
    return Joints(*(getattr(found, f.name)[keep] for f in dataclasses.fields(Joints)))


def spanning_tree(a: np.ndarray, b: np.ndarray, weight: np.ndarray, n: int) -> np.ndarray:
    """Indices of the heaviest joints that tie every connected group of shards together (Kruskal's maximum
    spanning forest; the loop is sequential by nature)."""
    parent = list(range(n))

    def root(i: int) -> int:
        while parent[i] != i:
            parent[i] = parent[parent[i]]
            i = parent[i]
        return i

    keep = []
    for k in np.argsort(-weight, kind="stable").tolist():
        ra, rb = root(int(a[k])), root(int(b[k]))
        if ra != rb:
            parent[ra] = rb
            keep.append(k)
    return np.array(sorted(keep), dtype=np.int64)


def _bridges(polys, ply, share, free, sheet_z, t_i: float, h: float, sigma: float, g: float, eps: float,
             neighbours: tuple | None = None) -> list[Joints]:
    """Joints between neighbouring shards of one ply, across the crack the sheet bridges (module doc);
    ``neighbours`` as :func:`joints` takes them."""
    n = len(polys)
    sheets = len(sheet_z)
    parts, owner = shapely.get_parts(polys, return_index=True)        # part by part, as in :func:`joints`
    pa, pb = shapely.STRtree(parts).query(parts, predicate="dwithin", distance=NEIGHBOUR_GAP)
    qa, qb = owner[pa], owner[pb]
    keep = (qa < qb) & (ply[qa] == ply[qb]) & ~free[qa] & ~free[qb]
    pa, pb, qa, qb = pa[keep], pb[keep], qa[keep], qb[keep]
    if not len(qa) and (neighbours is None or not len(neighbours[0])):
        return []
    grown = shapely.buffer(parts, 0.5 * NEIGHBOUR_GAP, quad_segs=2)
    cut = shapely.intersection(grown[pa], grown[pb])
    a_cut = shapely.area(cut)
    ok = a_cut > 0.0
    a_idx, b_idx, total, cx, cy = _pairs_centroids(qa[ok], qb[ok], cut[ok], a_cut[ok], n)
    if neighbours is not None and len(neighbours[0]):
        na, nb, length, nx, ny = (np.asarray(v) for v in neighbours)
        na, nb = np.minimum(na, nb).astype(np.int64), np.maximum(na, nb).astype(np.int64)
        new = (na != nb) & (ply[na] == ply[nb]) & ~free[na] & ~free[nb] & ~np.isin(na * n + nb, a_idx * n + b_idx)
        a_idx, b_idx = np.r_[a_idx, na[new]], np.r_[b_idx, nb[new]]
        total, cx, cy = np.r_[total, length[new] * NEIGHBOUR_GAP], np.r_[cx, nx[new]], np.r_[cy, ny[new]]
    sheet = np.minimum(ply[a_idx], sheets - 1)            # the sheet this ply lies on (ply 0: sheet 0)
    length = total / NEIGHBOUR_GAP * np.minimum(share[a_idx, sheet], share[b_idx, sheet])   # m of crack bridged
    ok = length > 0.0
    length = length[ok]
    free_length = FREE_LENGTH_PLIES * h
    pivot = np.column_stack([cx, cy, sheet_z.mean(axis=1)[sheet]])[ok]
    stiffness = 3.0 * g * t_i * length / free_length
    return [Joints(a_idx[ok], b_idx[ok], pivot, length * t_i, sigma * t_i * length, stiffness,
                   np.full(len(length), eps * free_length), stiffness * h * h)]


def groups(a: np.ndarray, b: np.ndarray, n: int) -> np.ndarray:
    """(n,) int: the connected group of each of n shards tied by joints (a, b)."""
    graph = coo_matrix((np.ones(len(a)), (np.asarray(a, np.int64), np.asarray(b, np.int64))), shape=(n, n))
    return connected_components(graph, directed=False)[1]
