"""Chemically strengthened glass: fragments whose areas follow an exponential distribution. SI units.

Dawara & Viswanathan (arXiv 2602.20443, 2026) find that the cumulative fragment-area distribution of
projectile-impacted chemically toughened glass is exponential and that curves for different impacts
collapse when areas are divided by their mean; Tang et al. (Front. Mater. 2:50, 2015) that higher central
tension gives smaller fragments. The pieces here come from binary fragmentation at a rate proportional to
a piece's area, each split by a straight crack through a random point at a random angle: with that rate
the area distribution tends to an exponential whatever the start (Ziff & McGrady, J. Phys. A 18, 1985).
"""

from __future__ import annotations

import math
from typing import Callable

import numpy as np
import shapely

from . import dicing

#: A round splits each piece with a chance proportional to its area, the largest with this chance.
SPLIT_CHANCE = 0.5
MAX_ROUNDS = 2000


def stored_energy(material, central_tension: float) -> float:
    """Stored energy density (J/m^3) on the tempered scale: 0.8 (1 - nu) CT^2 / E.

    For a thermal profile (CT = sigma_s / 2) it equals U_D = (1 - nu) sigma_s^2 / (5 E) (see physics).
    """
    return 0.8 * (1.0 - material.poisson_ratio) * central_tension ** 2 / material.youngs_modulus


def mean_fragment_area(material, central_tension: float, kinetic_energy: float, pane_volume: float | None) -> float:
    """Mean fragment area (m^2): the tempered-glass energy law at the stored plus the impact energy density.

    Heuristic: 50 x 50 mm / N50(U), N50 = 0.72 (U / kJ m^-3)^1.63 (dicing.n50_fit), with
    U = :func:`stored_energy` + kinetic energy / pane volume, clamped to [1e-9, 10] m^2.
    """
    u = stored_energy(material, central_tension)
    if pane_volume:
        u += kinetic_energy / pane_volume
    n50 = dicing.n50_fit(u)
    return float(min(10.0, max(1.0e-9, dicing.SQUARE_AREA / n50))) if n50 > 0 else 10.0


def fragments(polygon: shapely.Polygon, mean_area: float, rng: np.random.Generator,
              measure: Callable[[np.ndarray], np.ndarray] | None = None, total_area: float | None = None,
              sample: Callable | None = None) -> np.ndarray:
    """Pieces (shapely Polygons tiling ``polygon``) whose mean area is ``mean_area`` m^2.

    When ``polygon`` lies in a chart of a curved pane: ``measure(pieces)`` gives each piece's area (m^2) on
    the glass, which the split rate follows, and ``total_area`` (m^2) the glass's, which sets the piece count
    (defaults: the chart's own areas), and ``sample(pieces, bounds, rng)`` each crack's point ((k,), (k,) m),
    uniform over the glass of its piece (default: uniform in the piece's bounding box in the plane).
    """
    area_of = shapely.area if measure is None else measure
    total = polygon.area if total_area is None else total_area
    target = max(1, int(round(total / mean_area)))
    pieces = np.array([polygon], dtype=object)
    areas = area_of(pieces)                     # each piece's, measured once when it is made
    for _ in range(MAX_ROUNDS):
        if len(pieces) >= target:
            break
        split = rng.uniform(0.0, 1.0, len(pieces)) < SPLIT_CHANCE * areas / areas.max()
        chosen = pieces[split]
        if len(chosen) == 0:
            continue
        parts = split_pieces(chosen, rng, sample)
        pieces = np.concatenate([pieces[~split], parts])
        areas = np.concatenate([areas[~split], area_of(parts)])
    return pieces


def split_pieces(chosen: np.ndarray, rng: np.random.Generator, sample: Callable | None = None) -> np.ndarray:
    """The parts of polygons ``chosen``, each split by a straight crack through a point drawn by ``sample``
    (default: uniform in its bounding box) at a uniform angle (:func:`fragments`)."""
    x0, y0, x1, y1 = bounds = shapely.bounds(chosen).T
    if sample is None:
        px = rng.uniform(x0, x1)
        py = rng.uniform(y0, y1)
    else:
        px, py = sample(chosen, bounds, rng)
    theta = rng.uniform(0.0, math.pi, len(chosen))
    reach = 2.0 * np.hypot(x1 - x0, y1 - y0) + 1e-9
    tx, ty = np.cos(theta) * reach, np.sin(theta) * reach
    nx, ny = -ty, tx
    ring = np.stack([np.stack([px + tx, py + ty], 1), np.stack([px - tx, py - ty], 1),
                     np.stack([px - tx + nx, py - ty + ny], 1), np.stack([px + tx + nx, py + ty + ny], 1)], 1)
    halves = shapely.polygons(ring)
    one = shapely.intersection(chosen, halves)
    other = shapely.difference(chosen, halves)
    return dicing.polygon_parts(np.concatenate([one, other]))
