"""The scene file's value checkers: each names the key, the value and what is accepted. Pure."""

from __future__ import annotations

import math
from typing import Any

import numpy as np


class SceneError(ValueError):
    """A scene file problem: names the key, the value and what is accepted."""


def fail(where: str, key: str, value: Any, accepted: str):
    raise SceneError(f"{where}: key '{key}' = {value!r} (accepted: {accepted})")


def mapping(where: str, data: Any, key: str) -> dict:
    if not isinstance(data, dict):
        fail(where, key, data, "a mapping")
    return data


def require(where: str, data: dict, key: str, accepted: str):
    if key not in data:
        raise SceneError(f"{where}: missing key '{key}' (accepted: {accepted})")
    return data[key]


def number(where, key, value, low=-math.inf, high=math.inf, low_open=False, unit="") -> float:
    accepted = f"a number in {'(' if low_open else '['}{low:g}, {high:g}] {unit}".rstrip()
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        fail(where, key, value, accepted)
    v = float(value)
    if not math.isfinite(v) or v > high or v < low or (low_open and v == low):
        fail(where, key, value, accepted)
    return v


def integer(where, key, value, low, high) -> int:
    if isinstance(value, bool) or not isinstance(value, int) or not low <= value <= high:
        fail(where, key, value, f"an integer in [{low}, {high}]")
    return int(value)


def boolean(where, key, value) -> bool:
    if not isinstance(value, bool):
        fail(where, key, value, "true or false")
    return value


def vector(where, key, value, n, unit="") -> np.ndarray:
    if (not isinstance(value, (list, tuple)) or len(value) != n
            or not all(isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v) for v in value)):
        fail(where, key, value, f"a list of {n} finite numbers {unit}".rstrip())
    return np.array(value, float)


def points(where, key, value, dim) -> np.ndarray:
    if not isinstance(value, list) or len(value) < 3:
        fail(where, key, value, f"a list of at least 3 [{', '.join('xyz'[:dim])}] points (m)")
    return np.array([vector(where, f"{key}[{i}]", p, dim, "(m)") for i, p in enumerate(value)])


def text(where, key, value) -> str:
    if not isinstance(value, str) or not value:
        fail(where, key, value, "a non-empty string")
    return value


def check_keys(where, data, allowed):
    for key in data:
        if key not in allowed:
            fail(where, key, data[key], "one of " + ", ".join(sorted(allowed)))
