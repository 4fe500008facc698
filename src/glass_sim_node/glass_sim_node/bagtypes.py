"""The project's interfaces as a rosbags typestore, read from the .msg definitions (no rclpy)."""

from __future__ import annotations

import os
import pathlib

from rosbags.typesys import Stores, get_typestore, get_types_from_msg

PACKAGE = "glass_fracture_msgs_py"


def msg_dir() -> pathlib.Path:
    """The installed ``share/glass_fracture_msgs_py/msg`` folder, or the source tree's."""
    for prefix in os.environ.get("AMENT_PREFIX_PATH", "").split(os.pathsep):
        candidate = pathlib.Path(prefix) / "share" / PACKAGE / "msg"
        if prefix and candidate.is_dir():
            return candidate
    return pathlib.Path(__file__).resolve().parents[2] / PACKAGE / "msg"


def typestore():
    """Jazzy's standard types plus every message of glass_fracture_msgs_py."""
    store = get_typestore(Stores.ROS2_JAZZY)
    types = {}
    for path in sorted(msg_dir().glob("*.msg")):
        types.update(get_types_from_msg(path.read_text(), f"{PACKAGE}/msg/{path.stem}"))
    store.register(types)
    return store
