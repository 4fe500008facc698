"""The node's side of the fracture workers: one pool for the current ``workers``/``scheduler``, jobs in,
finished outcomes out on the executor thread, and the time-budget prediction."""

from __future__ import annotations

import itertools
import math
import queue
from typing import Any, Callable

from .workers import LocalPool, Outcome


def make_pool(scheduler: str, workers: int, on_done, log=None):
    """A :class:`DaskPool` on ``scheduler`` when it is set, else a :class:`LocalPool` of ``workers``."""
    if scheduler:
        from .dask_pool import DaskPool
        return DaskPool(scheduler, on_done, log=log)
    return LocalPool(workers, on_done, log=log)


#: Worker wall time per *predicted* shard (s; ``predicted_shards`` over-estimates, so this is less than
#: the time per made shard). Measured on the 2-core development machine: 16 us per predicted shard for
#: a 200-radial, 40-ring pattern (24,600 predicted, 4,416 made, 0.38 s); 64 us for the default 270-shard
#: contact, where fixed costs dominate. The dispatcher refines it from the contacts it computes.
SECONDS_PER_SHARD = 2.0e-5
#: Contacts predicted at fewer shards than this do not refine the rate.
LEARN_FROM = 5000


class Dispatcher:
    """The node's side of the pool: submit jobs, drain finished ones on the executor thread.

    ``wake()`` is called (from any thread) whenever an outcome is ready; the executor thread then calls
    :meth:`drain`. Each job is answered exactly once: a late duplicate (a Dask task finishing after the
    budget cancelled it) is dropped. ``workers`` and ``scheduler`` apply at the next submitted contact:
    the previous pool finishes the jobs it holds and is then closed.
    """

    def __init__(self, workers: int, scheduler: str, wake: Callable[[], None], log=None):
        self._wake = wake
        self._log = log or (lambda _msg: None)
        self._ids = itertools.count(1)
        self._outbox: queue.SimpleQueue = queue.SimpleQueue()
        self._context: dict[int, Any] = {}
        self._config = (int(workers), scheduler)
        self._pool = None
        self._pool_config = None
        self._retired: list = []
        self.seconds_per_shard = SECONDS_PER_SHARD

    def configure(self, workers: int | None = None, scheduler: str | None = None) -> None:
        w, s = self._config
        self._config = (w if workers is None else int(workers), s if scheduler is None else scheduler)

    @property
    def pool(self):
        """The pool for the current configuration, started (or replaced) on first use."""
        if self._pool is None or self._pool_config != self._config:
            if self._pool is not None:
                self._retired.append(self._pool)
            workers, scheduler = self._config
            self._pool = make_pool(scheduler, workers, self._done, log=self._log)
            self._pool_config = self._config
            self._log(f"fracture work on {'Dask scheduler ' + scheduler if scheduler else f'{workers} local workers'}")
        return self._pool

    def submit(self, contact, overrides, laws, budget: float, context: Any) -> int:
        """Queue ``compute(contact, overrides, laws)``; ``context`` comes back with its outcome."""
        job_id = next(self._ids)
        self._context[job_id] = context
        self.pool.submit(job_id, (contact, dict(overrides), laws), budget)
        return job_id

    def wait_ready(self, timeout: float) -> bool:
        """Wait up to ``timeout`` s for the current pool's workers to be up and warm (a Dask pool: at once)."""
        wait = getattr(self.pool, "wait_ready", None)
        return True if wait is None else wait(timeout)

    def in_flight(self) -> int:
        return len(self._context)

    def _done(self, job_id: int, outcome: Outcome) -> None:
        self._outbox.put((job_id, outcome))
        self._wake()

    def drain(self) -> list[tuple[Any, Outcome]]:
        """(context, outcome) of every job answered since the last call; executor thread only."""
        done = []
        while True:
            try:
                job_id, outcome = self._outbox.get_nowait()
            except queue.Empty:
                break
            context = self._context.pop(job_id, None)
            if context is None:
                continue
            done.append((context, outcome))
        for old in [p for p in self._retired if p.pending() == 0]:
            self._retired.remove(old)
            old.close()
        return done

    def learn(self, seconds: float, predicted: float) -> None:
        """Refine :attr:`seconds_per_shard` from a computed contact of at least :data:`LEARN_FROM` predicted
        shards (in a small one the fixed costs dominate and would inflate the rate)."""
        if predicted >= LEARN_FROM and seconds > 0:
            self.seconds_per_shard = 0.8 * self.seconds_per_shard + 0.2 * seconds / predicted

    def refusal(self, predicted: float, budget: float) -> str:
        """Why a contact predicted at ``predicted`` shards is refused under ``budget`` s ('' = it is not)."""
        if budget <= 0 or not math.isfinite(predicted):     # no limit, or no prediction (a curved pane)
            return ""
        seconds = predicted * self.seconds_per_shard
        if seconds <= budget:
            return ""
        return (f"refused: predicted {predicted:.0f} shards x {1e6 * self.seconds_per_shard:.0f} us per shard "
                f"= {seconds:.3g} s exceed time_budget = {budget:g} s")

    def close(self) -> None:
        for pool in self._retired + ([self._pool] if self._pool is not None else []):
            pool.close()
        self._retired, self._pool = [], None
