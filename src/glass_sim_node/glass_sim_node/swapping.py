"""The sim node's side of a swap: a contact whose answer is in (or overdue) becomes shards in the world, or the
pane stays whole and says why; the energy budget it opens; the ``swap`` event once the shards have moved."""

from __future__ import annotations

import time

from .convert import shard_set_from_msg


class Swapping:
    """SimNode mixin: finishing a contact (:meth:`_finish`) and reporting its swap (:meth:`_report_moving`)."""

    def _finish(self, contact_id: int, contact, arrived, timeout: float, forecast=None) -> None:
        self._energy_swapped = (-1, 0.0)
        with self._lock:
            self._waiting.pop(contact_id, None)
            self._arrived.pop(contact_id, None)       # a second copy (the forecast's answer and the topic's)
            received = self._received.pop(contact_id, None)
        stages = self._stages.pop(contact_id, {})
        stages.update(received=received, taken=time.monotonic())
        pending = self._forecasts.get(contact_id)      # asked ahead, not answered in time: no bodies parked
        if pending is not None and pending.awaited:
            self._forecasts.pop(contact_id)
            self._forget(pending)
        if arrived is None:
            self.get_logger().warning(f"contact {contact_id}: no shards within {timeout:g} s "
                                      f"(is glass_fracture_node running?); pane '{contact.pane.id}' stays whole")
            self.world.bounce(contact)
            self.event("timeout", contact_id=contact_id, pane=contact.pane.id, timeout=timeout)
            return
        if not arrived.success:
            self.get_logger().warning(f"contact {contact_id}: fracture failed ({arrived.reason}); pane stays whole")
            self.world.bounce(contact)
            self.event("fracture_failed", contact_id=contact_id, reason=arrived.reason)
            return
        if len(arrived.vertex_offsets) == 0:        # success without shards: the pane holds
            self.get_logger().info(f"contact {contact_id}: {arrived.reason}")
            self.world.bounce(contact)
            self.event("hold", contact_id=contact_id, pane=contact.pane.id, reason=arrived.reason,
                       speed=float(arrived.parameters.impact_speed),
                       breaking_speed=float(arrived.parameters.breaking_speed.value))
            return
        parked = 0
        self._gc_window.open()                         # closed after the shards' first step (_report_moving)
        if forecast is not None and forecast.shards is not None:
            shards, parked = forecast.shards, forecast.parked
        else:
            shards = shard_set_from_msg(arrived)
        stages["converted"], cpu = time.monotonic(), time.thread_time()
        report = self.world.swap(contact, shards, parked=forecast if parked else None)
        stages["built"], cpu = time.monotonic(), {"build": time.thread_time() - cpu}
        # each later swap brings its impactor's energy and its pane's height on top of what the world holds
        # a later swap adds its pane's height: every impactor's energy is in the world from the start
        self._energy_available = (self._energy_available + report.energy_pane if self._energy_available
                                  else report.energy_available)
        self._energy_max = max(self._energy_max, report.energy_after)
        self._energy_swapped = (self.world.steps, report.energy_after)
        self._shard_sets[contact_id] = shards
        p = arrived.parameters
        note = (f"contact {contact_id}: swapped '{contact.pane.id}' for {report.shards} shards ({report.held} held by "
                f"the frame); momentum error {100 * report.momentum_error:.3g} %")      # logged after the first step
        fracture = float(arrived.derive_seconds + arrived.pattern_seconds + arrived.fracture_seconds
                         + arrived.pieces_seconds)
        event = dict(time=round(self.world.time, 6), contact_id=contact_id, pane=contact.pane.id, shards=report.shards,
                     held=report.held,
                     speed=float(p.impact_speed), speed_hat=float(p.speed_hat), kinetic_energy=float(p.kinetic_energy),
                     radials=int(p.radials.value), concentrics=int(p.concentrics.value),
                     momentum_brought=report.transfer.brought.tolist(), momentum_given=report.measured_given.tolist(),
                     momentum_kept=report.measured_kept.tolist(), momentum_error=report.momentum_error,
                     impactor_velocity_after=report.transfer.impactor_velocity.tolist(),
                     energy_available=report.energy_available, energy_after=report.energy_after,
                     bonds=report.bonds, fracture_seconds=fracture, stages=stages, cpu=cpu,
                     forecast=forecast is not None,
                     parked=parked, forecast_lead=(stages["detected"] - forecast.received) if forecast else 0.0)
        self._moving.append((note, event))

    def _report_moving(self) -> None:
        """The swap events of shards that have now taken their first step: ``latency`` (s) from the contact to
        the shards moving in the world, and ``stages`` (s each): sent (contact found -> ContactEvent out, with
        discovery), answered (-> ShardArray in: the fracture node's own ``fracture_seconds`` plus both wires),
        queued (-> the world thread takes it), convert, build (the swap's bodies), handover (the rest of the swap's
        tick: clock, poses, the real-time pacing), first_step (the world's step itself). A forecast contact
        (``forecast`` true) had its answer ``forecast_lead`` s before it and ``parked`` bodies built: answered,
        queued and convert are then ~0 and build is giving the parked bodies their motion plus building the rest.
        ``cpu`` (s): the world thread's own CPU time in build and first_step (on a shared machine the stages' wall
        time also holds the time the thread waited for a core)."""
        now, cpu = time.monotonic(), time.thread_time()
        self._announce()                               # forecast contacts: out on `contacts` now (prefracture.py)
        for note, event in self._moving:
            self.get_logger().info(note)
            t = event["stages"]
            marks = [("sent", t.get("sent")), ("answered", t.get("received") or t["taken"]), ("queued", t["taken"]),
                     ("convert", t["converted"]), ("build", t["built"]), ("handover", t.get("stepping")),
                     ("first_step", now)]
            previous, stages = t["detected"], {}
            for name, mark in marks:
                mark = previous if mark is None else mark
                stages[name] = mark - previous
                previous = mark
            if "first_step" in event["cpu"]:
                event["cpu"]["first_step"] += cpu
            event.update(stages=stages, latency=now - t["detected"])
            self.event("swap", **event)
        self._moving.clear()
        self._gc_window.close()
