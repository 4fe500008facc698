"""The sim node's numeric parameters: accepted ranges, checked by the node itself so a refusal says why.

rclpy (Jazzy) applies a descriptor's ``floating_point_range`` before any on-set callback and refuses in
its own words, logging nothing. So the range lives here and in the descriptor's ``additional_constraints``
(shown by ``ros2 param describe``); the node checks it at start-up and in its on-set callback, and the
caller and the log get the same reason: the name, the value and the accepted range.
"""

from __future__ import annotations

import dataclasses
import math

from rcl_interfaces.msg import ParameterDescriptor


@dataclasses.dataclass(frozen=True)
class Range:
    low: float
    high: float
    unit: str
    description: str


RANGES: dict[str, Range] = {
    "swap_timeout": Range(0.01, 600.0, "s", "s to wait for shards before the pane stays whole"),
    "pose_rate": Range(0.1, 10000.0, "Hz", "Hz of sim time for shard_poses"),
    "marker_rate": Range(0.0, 100.0, "Hz", "Hz of sim time for shard_markers; 0 = off"),
    "breaking_speed": Range(0.0, 1e4, "m/s", "m/s, a sim-side floor: slower contacts bounce without asking the "
                            "fracture node; above it the fracture node's own breaking_speed decides"),
    "hold_release_speed": Range(0.0, 1e4, "m/s", "m/s: framed edge shards given more leave the frame"),
    "cluster_min_shards": Range(1, 1e9, "shards", "diced (tempered) panes of at least this many fragments move as "
                                "clusters until they strike something; takes effect at the next swap"),
    "forecast_horizon": Range(0.01, 10.0, "s", "s of sim time a free impactor's path is forecast ahead for its "
                              "first contact with a pane (pre-fracture); live"),
    "cluster_size": Range(0.005, 10.0, "m", "m, edge of the grid cells that group a diced pane's fragments into "
                          "clusters; takes effect at the next swap"),
}


def ranged(name: str) -> ParameterDescriptor:
    """The descriptor of a ranged parameter: the range as text, enforced by :func:`refusal`, not by rclpy."""
    r = RANGES[name]
    return ParameterDescriptor(description=r.description,
                               additional_constraints=f"a number in [{r.low:g}, {r.high:g}] {r.unit}")


def refusal(name: str, value) -> str | None:
    """Why ``value`` is refused for ``name`` (name, value, accepted range), or None if it is accepted."""
    r = RANGES.get(name)
    if r is None:
        return None
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value) \
            or not r.low <= value <= r.high:
        return f"parameter '{name}' = {value!r} out of range (accepted: [{r.low:g}, {r.high:g}] {r.unit})"
    return None
