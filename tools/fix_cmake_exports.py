"""Point the ROS 2 wheels' CMake exports at this virtual environment.

The PyPI wheels of ROS 2 Jazzy were built on a machine whose Python lived
under ``/opt/python/cp311-cp311``; their exported CMake targets still name
that machine's Python and numpy include folders, so building a custom
interface package with colcon fails.  This rewrites those paths, in place,
to the running interpreter's include folder and numpy's include folder.
Idempotent: a second run finds nothing to change.
"""

from __future__ import annotations

import pathlib
import re
import sys
import sysconfig

import numpy

BUILD_PREFIX = re.compile(r"/opt/python/cp3\d+-cp3\d+")


def replacements() -> list[tuple[re.Pattern[str], str]]:
    py_include = sysconfig.get_paths()["include"]
    np_include = numpy.get_include()
    return [
        (re.compile(BUILD_PREFIX.pattern + r"/lib/python3\.\d+/site-packages/numpy/_core/include"), np_include),
        (re.compile(BUILD_PREFIX.pattern + r"/include/python3\.\d+"), py_include),
    ]


def main() -> int:
    share = pathlib.Path(sys.prefix) / "share"
    rules = replacements()
    changed = 0
    for path in share.glob("*/cmake/*.cmake"):
        text = path.read_text()
        if "/opt/python/" not in text:
            continue
        new = text
        for pattern, target in rules:
            new = pattern.sub(target.replace("\\", "/"), new)
        if new != text:
            path.write_text(new)
            changed += 1
    leftover = [p for p in share.glob("*/cmake/*.cmake") if BUILD_PREFIX.search(p.read_text())]
    print(f"fix_cmake_exports: rewrote {changed} file(s)")
    if leftover:
        print("fix_cmake_exports: paths left unrewritten in:", *leftover, sep="\n  ")
        return 1
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
