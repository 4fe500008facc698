"""When a forecast contact stands for the real one (pre-fracture: the sim asks for a contact's shards ahead).

Both sides use these tolerances: the simulation, to take the shards and bodies it prepared for a forecast contact
when the real contact comes, and the fracture node, to answer that contact on ``shards`` with the ShardArray it
computed for the forecast. The forecast integrates the impactor's free flight with Bullet itself, so a forecast
that holds equals the real contact bit for bit; the tolerances only absorb rounding (a rotating impactor's
orientation copied through a quaternion). They are far below anything the fracture resolves: shard vertices go
on the wire as float32, about 6e-8 m apart at 1 m from the pane's origin; the pattern's counts (radials,
rings) are rounded from quantities that vary smoothly with the speed.
"""

from __future__ import annotations

import math

#: m: largest difference of the contact point (and of the contact patch radius)
POINT_TOLERANCE = 1e-9
#: m/s: largest difference of any component of the impactor's velocity
VELOCITY_TOLERANCE = 1e-9
#: 1: largest difference of any component of the unit contact normal
NORMAL_TOLERANCE = 1e-9


def _close(a, b, tolerance: float) -> bool:
    return all(abs(float(getattr(a, k)) - float(getattr(b, k))) <= tolerance for k in "xyz")


def same_contact(a, b) -> bool:
    """Whether two ContactEvent messages are the same contact to rounding: the same contact id, seed, pane (every
    field: pose, outline, holes, mesh, material), impactor (id, mass), and point, velocity, normal and patch radius
    within the tolerances above. The header stamp (sim time) is not compared: the fracture does not read it."""
    if (a.contact_id != b.contact_id or a.seed != b.seed or a.impactor_id != b.impactor_id
            or a.impactor_mass != b.impactor_mass or a.pane != b.pane):
        return False
    if not math.isclose(a.impactor_radius, b.impactor_radius, rel_tol=0.0, abs_tol=POINT_TOLERANCE):
        return False
    return (_close(a.point, b.point, POINT_TOLERANCE) and _close(a.velocity, b.velocity, VELOCITY_TOLERANCE)
            and _close(a.normal, b.normal, NORMAL_TOLERANCE))
