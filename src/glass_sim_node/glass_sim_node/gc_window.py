"""The garbage collector kept out of the swap window: from the shards' arrival to their first step.

A full collection of the sim's process takes ~15-50 ms (it walks every Python object of the world), and one
that lands in the swap window delays the shards by that much. :class:`SwapWindow` disables the collector for
the window and, when it closes, freezes what the process then holds (:func:`gc.freeze`: the scene, the world
and the swapped shards live on) so the next full collections walk only what came after.
"""

from __future__ import annotations

import gc


class SwapWindow:
    """``open()`` disables the collector (when it was enabled); ``close()`` restores it and freezes the heap."""

    def __init__(self):
        self._paused = False

    def open(self) -> None:
        if not self._paused and gc.isenabled():
            gc.disable()
            self._paused = True

    def close(self) -> None:
        if self._paused:
            self._paused = False
            gc.freeze()
            gc.enable()
