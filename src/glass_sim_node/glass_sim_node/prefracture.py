"""The sim node's pre-fracture: forecast contacts sent ahead to the fracture node, their answers parked.

The ROS side of :mod:`.world.parked`. While an impactor flies freely the world forecasts its first contact with a
pane (``forecast_horizon`` s of sim time ahead, tried again every FORECAST_EVERY s while there is none); the
forecast contact goes to the fracture node through its ``fracture`` service (a Fracture request without
overrides, so nothing appears on ``shards``), with the contact id and seed the real contact will have. The
answer's shards are parked in the world: in real time a few bodies per step, in the time the step would sleep;
in lockstep the world waits for the answer at the forecast and parks every body at once (the same sim step each
run, so a lockstep run stays deterministic; for the same reason a lockstep sim whose fracture node is there but whose
``fracture`` service is not discovered yet waits for it once, up to SERVICE_DISCOVERY s).

At the real contact a forecast that equals it to rounding (:func:`World.forecast_for`) is used at once: the
ContactEvent still goes out on ``contacts`` (recorders see it; the fracture node answers it on ``shards`` from
its copy of the forecast's answer, which the sim then ignores: the contact is no longer waiting), and the swap
takes the parked bodies. A forecast still unanswered at the contact lets the contact wait as always; its answer
counts when it comes first. The fracture node may die after answering: the swap needs nothing more from it.

Parameters (both live, from the next step): ``forecast`` (bool; off discards every forecast and its bodies) and
``forecast_horizon`` (s).

A forecast's answer was made with the fracture node's parameters of that moment. Any other node's parameter
change on ``/parameter_events`` (``ros2 param set /fracture_node radials 12``) voids every forecast not yet swapped,
so the real contact is fractured with the new values; the next attempt asks again.
"""

from __future__ import annotations

import math
import time

from glass_fracture_msgs_py.srv import Fracture
from rcl_interfaces.msg import ParameterEvent

from .convert import contact_to_msg, shard_set_from_msg

#: s between repeats of an unanswered forecast request (a reply can be lost while discovery completes; the
#: fracture node answers a repeat from the same computation)
RESEND_INTERVAL = 1.0

#: s of sim time between forecast attempts for an impactor without one (none found, or the last one voided)
FORECAST_EVERY = 0.1
#: s of wall clock a real-time step keeps free after parking, before its next step is due
PARK_MARGIN = 0.0005
#: s a lockstep sim waits, once, for the ``fracture`` service of a fracture node that listens on ``contacts``
SERVICE_DISCOVERY = 5.0


class Prefracture:
    """SimNode mixin: forecasts, their requests and answers, parking in the world's spare time."""

    def _init_prefracture(self) -> None:
        self.fracture_client = self.create_client(Fracture, "fracture")
        self._forecast_on = bool(self.get_parameter("forecast").value)
        self._horizon = float(self.get_parameter("forecast_horizon").value)
        self._forecasts: dict[int, object] = {}      # contact id -> world Forecast asked for (or being used)
        self._next_forecast: dict[int, int] = {}     # id(impactor spec) -> world step of the next attempt
        self._changed_node = ""                        # a node whose parameters changed since the last check
        self._service_waited = False                   # lockstep waited once for the service's discovery
        self._announcing: list[tuple] = []             # forecast contacts swapped, out on `contacts` after the step
        self.create_subscription(ParameterEvent, "/parameter_events", self._on_parameter_event, 100)

    def _reset_prefracture(self) -> None:
        self._announcing.clear()
        for f in self._forecasts.values():
            self._forget(f)
        self._forecasts.clear()
        self._next_forecast.clear()

    def _ids(self, index: int) -> tuple[int, int]:
        """(contact id, pattern seed) of the world's contact number ``index``."""
        return self._session + index + 1, self.scene.world.seed * 1_000_003 + index + 1

    # -- the world thread -------------------------------------------------------------------------------
    def _forecast_step(self, real_time: bool) -> None:
        """After a step: drop voided forecasts, park answered ones, ask for new ones (lockstep: wait and park)."""
        world = self.world
        self._void_on_parameter_change()
        if not self._forecast_on:
            for f in list(world.forecasts):
                world.drop(f, "forecast switched off")
        for cid, f in list(self._forecasts.items()):
            if f.void:
                self._forecasts.pop(cid)
                self._forget(f)
                self.event("forecast_void", contact_id=cid, reason=f.void)
            elif f.answer is not None and not f.handled and f in world.forecasts:
                self._park(f)
            elif f.answer is None and time.monotonic() >= f.resend:
                self._request(f)
        if not self._forecast_on:
            return
        every = max(1, round(FORECAST_EVERY / world.dt))
        for imp in world.impactors:
            key = id(imp.spec)
            if world.steps < self._next_forecast.get(key, 0) or any(f.contact.impactor is imp.spec
                                                                    for f in world.forecasts):
                continue
            self._next_forecast[key] = world.steps + every
            if not self.fracture_client.service_is_ready() and not (not real_time and self._discover_service()):
                continue
            f = world.forecast(imp.spec, self._horizon)
            if f is None or not world.breaks(f.contact):
                continue                       # none, or it would bounce: the contact path alone
            self._ask(f)
            if not real_time:                  # lockstep: wait here, park every body now
                deadline = time.monotonic() + self.get_parameter("swap_timeout").value
                while f.answer is None and time.monotonic() < deadline and not self._stop:
                    self._wake.wait(0.05)
                    self._wake.clear()
                    if f.answer is None and time.monotonic() >= f.resend:
                        self._request(f)
                if f.answer is not None:
                    self._park(f)
        if not real_time and world.parking() and not self._moving:    # not between a swap and its first step
            world.park_some(math.inf)

    def _discover_service(self) -> bool:
        """Lockstep: a fracture node is there (it listens on ``contacts`` and publishes ``shards``) but its service
        is not discovered yet: wait up to SERVICE_DISCOVERY s for it, once in the node's life, so that whether a
        lockstep run forecasts does not depend on how fast discovery was."""
        if self._service_waited or self.contacts_pub.get_subscription_count() == 0 \
                or self.shards_sub.get_publisher_count() == 0:
            return False
        self._service_waited = True
        deadline = time.monotonic() + SERVICE_DISCOVERY
        while not self.fracture_client.service_is_ready() and time.monotonic() < deadline and not self._stop:
            time.sleep(0.01)
        return self.fracture_client.service_is_ready()

    def _void_on_parameter_change(self) -> None:
        """Another node's parameters changed: every forecast not yet swapped goes (its answer may be stale)."""
        with self._lock:
            changed, self._changed_node = self._changed_node, ""
        if changed:
            for f in list(self.world.forecasts):
                self.world.drop(f, f"parameters of {changed} changed")

    def _ask(self, f) -> None:
        f.contact_id, seed = self._ids(f.contact.index)
        f.message = contact_to_msg(f.contact, f.contact_id, seed)
        self._forecasts[f.contact_id] = f
        self._request(f)
        self.event("forecast", contact_id=f.contact_id, pane=f.contact.pane.id, impactor=f.contact.impactor.id,
                   contact_time=f.contact.time, horizon=self._horizon)

    def _request(self, f) -> None:
        future = self.fracture_client.call_async(Fracture.Request(contact=f.message))
        future.add_done_callback(lambda done, f=f: self._on_forecast_answer(f, done))
        f.futures.append(future)
        f.resend = time.monotonic() + RESEND_INTERVAL

    def _park(self, f) -> None:
        """The answer's shards to the world, to be parked (a failure or a holding pane parks nothing)."""
        f.handled = True
        answer = f.answer
        if answer.success and len(answer.vertex_offsets):
            bodies = self.world.park(f, shard_set_from_msg(answer))
            self.event("forecast_answered", contact_id=f.contact_id, shards=len(f.shards.mass), parking=bodies)

    def _forget(self, f) -> None:
        for future in f.futures:
            if not future.done():
                self.fracture_client.remove_pending_request(future)
                future.cancel()

    def _swap_forecast(self, contact, contact_id: int, msg, forecast, speed: float) -> None:
        """The contact as forecast, its answer in: the swap at once (no wait for a fracture node: it answered
        already); the ContactEvent goes out on ``contacts`` for the record once the shards took their first step
        (:meth:`_announce`), so neither its log lines nor the fracture node's copy of the answer arriving on
        ``shards`` (deserialised by this process, then ignored) take time from the swap window."""
        now = time.monotonic()
        contact.published = now
        self._stages[contact_id] = {"detected": now}
        note = (f"contact {contact_id}: '{contact.impactor.id}' on '{contact.pane.id}' at {contact.time:.4f} s, "
                f"{speed:.2f} m/s, as forecast ({forecast.parked} bodies parked, answered "
                f"{now - forecast.received:.3f} s ago)")
        fields = dict(contact_id=contact_id, pane=contact.pane.id, impactor=contact.impactor.id,
                      contact_time=contact.time, speed=speed, point_world=contact.point_world.tolist(), forecast=True)
        self._announcing.append((msg, note, fields, self.world.time))
        self._finish(contact_id, contact, forecast.answer, self.get_parameter("swap_timeout").value, forecast)

    def _announce(self) -> None:
        """The forecast contacts swapped since the last step: out on ``contacts``, logged, and their ``contact``
        event (stamped with the sim time of the contact's step)."""
        for msg, note, fields, at in self._announcing:
            self.contacts_pub.publish(msg)
            self.get_logger().info(note)
            self.event("contact", at=at, **fields)
        self._announcing.clear()

    def _park_in_spare_time(self, ahead: float) -> None:
        """Real time: park bodies for ``ahead`` s less PARK_MARGIN, the time this step would sleep."""
        if ahead > PARK_MARGIN and self.world.parking():
            self.world.park_some(time.monotonic() + ahead - PARK_MARGIN)

    # -- the executor thread ----------------------------------------------------------------------------
    def _on_parameter_event(self, event: ParameterEvent) -> None:
        # new_parameters alone is a node starting up (every rclpy node declares use_sim_time): not a change
        if event.node == self.get_fully_qualified_name() or not (event.changed_parameters or event.deleted_parameters):
            return
        with self._lock:
            self._changed_node = event.node
            for f in self._forecasts.values():
                f.awaited = False               # a contact waiting for this answer takes the topic's instead
    def _on_forecast_answer(self, f, future) -> None:
        if future.cancelled() or future.exception() is not None:
            return
        with self._lock:
            if f.answer is not None:            # a repeat's answer: the same
                return
            f.answer = future.result().result
            f.received = time.monotonic()
            if f.awaited and f.contact_id in self._waiting:   # its contact came first and waits for this answer
                self._arrived.setdefault(f.contact_id, f.answer)
                self._received.setdefault(f.contact_id, f.received)
        self._wake.set()
