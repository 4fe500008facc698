"""Imported by the fracture workers' fork server only: it runs :func:`.workers.warm_up` once, then freezes
what it holds out of the garbage collector's reach, so every worker forked from it starts warm and its full
collections skip the imported modules."""

import gc

from .workers import warm_up

warm_up()
gc.freeze()
