"""What the world keeps and reports: contacts, shard sets as received, swap reports, and its own body records.

Plain data (no pybullet). SI units; pane frame unless a field says world.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import shapely

from ..momentum import Transfer
from ..scene import ImpactorSpec, PaneSpec


@dataclasses.dataclass
class Contact:
    """A first contact between an impactor and an intact pane."""

    time: float                   # s, sim time
    pane: PaneSpec
    impactor: ImpactorSpec
    point_world: np.ndarray       # (3,) m
    point_pane: np.ndarray        # (3,) m, pane frame
    normal: np.ndarray            # (3,) unit, world, from the pane towards the impactor
    velocity: np.ndarray          # (3,) m/s, impactor relative to the pane, world frame
    index: int                    # 0, 1, ... in the order contacts happened
    radius: float = 0.0           # m, radius of the contact patch: the impactor's features touching first
    centre: np.ndarray | None = None   # (3,) m, world: the impactor's centre when it touches
    # bookkeeping of whoever handles the contact (wall-clock s; the message sent for it)
    published: float = 0.0
    deadline: float = 0.0
    resend: float = 0.0
    message: object = None


@dataclasses.dataclass
class ShardSet:
    """Shards of one contact as the fracture node sent them (pane frame)."""

    contact_id: int
    meshes: list[tuple[np.ndarray, np.ndarray, np.ndarray]]   # (vertices, triangles, face kinds)
    mass: np.ndarray              # (n,) kg
    centroid: np.ndarray          # (n, 3) m
    inertia: np.ndarray           # (n, 3, 3) kg m^2
    force_falloff: float          # m, decay length of the impulse (0 = touched only)
    pieces: list[list[np.ndarray]] | None = None   # convex prisms per shard (pane frame, m); None: compute them
    release_time: np.ndarray | None = None         # (n,) s after the contact each shard is freed (tempered dicing)
    # laminated panes (ShardArray.msg; defaults: monolithic): ply per shard, interlayer sheets and bonds
    ply: np.ndarray | None = None                  # (n,) ply of each shard, 0 = impact side; None = monolithic
    ply_z: np.ndarray = dataclasses.field(default_factory=lambda: np.zeros((0, 2)))         # (plies, 2) m
    interlayer_intact: bool = True
    interlayer_thickness: float = 0.0              # m
    interlayer_z: np.ndarray = dataclasses.field(default_factory=lambda: np.zeros((0, 2)))  # (sheets, 2) m
    interlayer_hole: np.ndarray = dataclasses.field(default_factory=lambda: np.zeros((0, 2)))  # (k, 2) m
    bond_shard: np.ndarray = dataclasses.field(default_factory=lambda: np.zeros(0, np.int64))
    bond_sheet: np.ndarray = dataclasses.field(default_factory=lambda: np.zeros(0, np.int64))
    bond_area: np.ndarray = dataclasses.field(default_factory=lambda: np.zeros(0))          # m^2
    joints: object = None          # the interlayer's joints (glass_fracture_api.packing.JointArrays); None: none sent


@dataclasses.dataclass
class SwapReport:
    contact_id: int
    shards: int
    held: int
    transfer: Transfer
    measured_given: np.ndarray    # (3,) kg m/s, read back from the bodies
    measured_kept: np.ndarray
    energy_available: float       # J: the world's energy just before the swap plus the pane's potential energy
    energy_pane: float            # J: the pane's potential energy above the ground
    energy_after: float           # J: the world's energy just after (less: the momentum sharing is inelastic)
    bonds: int = 0                # laminated panes: the interlayer's joints

    @property
    def momentum_error(self) -> float:
        """|given + kept - brought| / |brought|, measured on the bodies."""
        brought = self.transfer.brought
        return float(np.linalg.norm(self.measured_given + self.measured_kept - brought) / np.linalg.norm(brought))


@dataclasses.dataclass
class _Impactor:
    spec: ImpactorSpec
    body: int
    frozen: tuple | None = None   # held at a pending contact: (position, velocity, orientation)


@dataclasses.dataclass
class _Pane:
    spec: PaneSpec
    body: int | None
    polygon: shapely.Polygon
    rotation: np.ndarray
    intact: bool = True
    pending: bool = False


@dataclasses.dataclass
class _ShardBodies:
    contact_id: int
    bodies: list[int]
    axes: np.ndarray              # (n, 3, 3) principal axes in the pane frame
    centroid: np.ndarray          # (n, 3) pane frame
    hulls: list[np.ndarray]       # collision hull vertices of each body, body frame (m)
    calm: np.ndarray              # s each body has been slow
    masses: list[float]           # kg
    moments: np.ndarray           # (n, 3) principal moments of inertia (kg m^2)
    axes_conjugate: np.ndarray    # (n, 4) conjugate quaternions of ``axes``, kept for every pose read-out
    last_position: np.ndarray = None      # (n, 3) m, body positions at the last calm check
    last_orientation: np.ndarray = None   # (n, 4) their orientations
