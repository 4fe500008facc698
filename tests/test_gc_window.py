"""The sim's swap window keeps the garbage collector off and hands it back (glass_sim_node.gc_window)."""

import gc

from glass_sim_node.gc_window import SwapWindow


def test_window_disables_then_restores_and_freezes():
    assert gc.isenabled()
    frozen = gc.get_freeze_count()
    window = SwapWindow()
    try:
        window.open()
        assert not gc.isenabled()
        window.open()                      # a second swap in the same window: still one pause
        window.close()
        assert gc.isenabled()
        assert gc.get_freeze_count() > frozen
        window.close()                     # closing a closed window changes nothing
        assert gc.isenabled()
    finally:
        gc.enable()
        gc.unfreeze()


def test_window_leaves_a_disabled_collector_disabled():
    gc.disable()
    try:
        window = SwapWindow()
        window.open()
        window.close()
        assert not gc.isenabled()          # it was not ours to turn on
    finally:
        gc.enable()
