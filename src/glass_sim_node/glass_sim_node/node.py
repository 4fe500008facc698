"""``glass_sim_node``: a pybullet world that publishes contacts and swaps struck panes for shards.

Publishes ``contacts`` (ContactEvent), ``shard_poses`` (ShardPoses), ``/clock``, ``shard_markers``
(MarkerArray) and ``sim_events`` (std_msgs/String, one JSON object per event); subscribes
``shards`` (ShardArray). Publishes ``scene`` (SceneDescription, transient local) at the start and after
a reset. Services ``~/reset``, ``~/pause``, ``~/resume`` (std_srvs/Trigger). Client of the fracture node's
``fracture`` service for forecast contacts (pre-fracture, :mod:`.prefracture`).
The world runs in its own thread; only that thread touches pybullet.
"""

from __future__ import annotations

import gc
import json
import random
import signal
import threading
import time

import numpy as np
import rclpy
from glass_fracture_msgs_py.msg import ContactEvent, SceneDescription, ShardArray, ShardPoses
from rcl_interfaces.msg import ParameterDescriptor, SetParametersResult
from rclpy.exceptions import InvalidParameterTypeException, InvalidParameterValueException
from rclpy.executors import ExternalShutdownException, MultiThreadedExecutor
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from rclpy.signals import SignalHandlerOptions
from rosgraph_msgs.msg import Clock
from std_msgs.msg import String
from std_srvs.srv import Trigger
from visualization_msgs.msg import MarkerArray

from glass_fracture_api import FractureError, load_materials, share_file
from glass_fracture_api.params_check import UnknownParameterError, check_parameter_names

from .convert import contact_to_msg, poses_to_msg, scene_to_msg, shard_markers, stamp
from .description import describe
from .gc_window import SwapWindow
from .clusters import CLUSTER_MIN_SHARDS, CLUSTER_SIZE
from .materials import world_materials
from .parameters import RANGES, ranged, refusal
from .prefracture import Prefracture
from .scene import SceneError, load_scene
from .swapping import Swapping
from .world import World

#: the scene's bodies: the last description stays for late joiners (recorders, viewers)
SCENE_QOS = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.TRANSIENT_LOCAL)
#: as deep as the fracture node's writer: a burst of answers is not lost here
SHARDS_QOS = QoSProfile(depth=32, reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.TRANSIENT_LOCAL)
RELIABLE = QoSProfile(depth=100, reliability=ReliabilityPolicy.RELIABLE)
#: Lockstep runs far faster than real time: a recorder must not lose ticks while it is busy.
CLOCK_QOS = QoSProfile(depth=2000, reliability=ReliabilityPolicy.RELIABLE)
#: s between re-sends of a contact whose shards have not come back (the fracture node answers repeats from a cache)
RESEND_INTERVAL = 1.0


def default_scene() -> str:
    """The installed demo scene (ament index), or the source tree's."""
    return str(share_file("glass_sim_node", "config/scenes/demo.yaml", "config/scenes/demo.yaml"))


class SimNode(Prefracture, Swapping, Node):
    def __init__(self, **kwargs):
        super().__init__("glass_sim_node", **kwargs)
        self.declare_parameter("scene", default_scene(),
                               ParameterDescriptor(description="scene YAML file", read_only=True))
        self.declare_parameter("materials_file", "",
                               ParameterDescriptor(description="materials YAML; empty = installed", read_only=True))
        self.declare_parameter("real_time", False, ParameterDescriptor(
            description="true: step at wall-clock pace and swap when shards arrive; "
                        "false: lockstep, as fast as possible"))
        self.declare_parameter("swap_timeout", 10.0, ranged("swap_timeout"))
        self.declare_parameter("pose_rate", 60.0, ranged("pose_rate"))
        self.declare_parameter("marker_rate", 1.0, ranged("marker_rate"))
        self.declare_parameter("breaking_speed", 0.0, ranged("breaking_speed"))
        self.declare_parameter("hold_release_speed", 2.0, ranged("hold_release_speed"))
        self.declare_parameter("cluster_min_shards", CLUSTER_MIN_SHARDS, ranged("cluster_min_shards"))
        self.declare_parameter("cluster_size", CLUSTER_SIZE, ranged("cluster_size"))
        self.declare_parameter("forecast", True, ParameterDescriptor(
            description="pre-fracture: forecast each free impactor's first contact with a pane, ask the fracture "
                        "node for its shards ahead and build their bodies before the contact; live"))
        self.declare_parameter("forecast_horizon", 2.0, ranged("forecast_horizon"))
        self.declare_parameter("exit_when_done", False, ParameterDescriptor(
            description="exit after the scene's duration", read_only=True))
        self.declare_parameter("start_paused", False, ParameterDescriptor(
            description="wait for ~/resume before the first step (lets recorders and viewers connect)", read_only=True))
        check_parameter_names(self.get_name(), self._parameter_overrides, self.list_parameters([], 0).names)
        for name in RANGES:                    # values from the command line or a params file
            reason = refusal(name, self.get_parameter(name).value)
            if reason:
                raise FractureError(reason)
        self.add_on_set_parameters_callback(self._on_set_parameters)
        materials_path = self.get_parameter("materials_file").value or None
        self.materials = world_materials(load_materials(materials_path))
        self.scene = load_scene(self.get_parameter("scene").value, self.materials)
        self.world = World(self.scene, self.materials, breaking_speed=self.get_parameter("breaking_speed").value,
                           hold_release_speed=self.get_parameter("hold_release_speed").value)
        self.world.cluster_min_shards = int(self.get_parameter("cluster_min_shards").value)
        self.world.cluster_size = float(self.get_parameter("cluster_size").value)
        self.contacts_pub = self.create_publisher(ContactEvent, "contacts", RELIABLE)
        self.poses_pub = self.create_publisher(ShardPoses, "shard_poses", RELIABLE)
        self.clock_pub = self.create_publisher(Clock, "/clock", CLOCK_QOS)
        self.markers_pub = self.create_publisher(MarkerArray, "shard_markers", 1)
        self.events_pub = self.create_publisher(String, "sim_events", RELIABLE)
        self.scene_pub = self.create_publisher(SceneDescription, "scene", SCENE_QOS)
        self._scene_bodies = describe(self.scene)
        self.shards_sub = self.create_subscription(ShardArray, "shards", self._on_shards, SHARDS_QOS)
        self.create_service(Trigger, "~/reset", self._on_reset)
        self.create_service(Trigger, "~/pause", self._on_pause)
        self.create_service(Trigger, "~/resume", self._on_resume)
        self._lock = threading.Lock()
        self._arrived: dict[int, ShardArray] = {}
        self._received: dict[int, float] = {}          # contact id -> wall clock s its shards arrived
        self._stages: dict[int, dict] = {}              # contact id -> wall clock s of each stage so far
        self._moving: list[tuple[str, dict]] = []      # swaps whose first step is still to come: (log line, event)
        self._waiting: dict[int, object] = {}          # contact id -> world Contact
        self._wake = threading.Event()
        self._paused = bool(self.get_parameter("start_paused").value)
        self._reset_requested = False
        self._stop = False
        self.done = threading.Event()
        self._session = random.getrandbits(31) << 20   # contact ids differ between runs; pattern seeds do not
        self._markers: dict[int, list] = {}             # built on first demand: RViz may never look
        self._shard_sets: dict[int, object] = {}
        self._real_time = bool(self.get_parameter("real_time").value)
        self._energy_available = self._energy_max = self._energy_last = 0.0    # J, since the first swap
        self._energy_swapped = (-1, 0.0)                # (world step, J) the last swap measured the energy at
        self._apply_rates(self.get_parameter("pose_rate").value, self.get_parameter("marker_rate").value)
        self._wall_start = time.monotonic()
        self._gc_window = SwapWindow()                  # no garbage collection from shards in to their first step
        self._init_prefracture()
        self._thread = threading.Thread(target=self._run, name="world", daemon=True)
        self.get_logger().info(f"scene '{self.scene.source}': {len(self.scene.panes)} panes, "
                               f"{len(self.scene.impactors)} impactors, {len(self.scene.static)} static bodies")

    def _apply_rates(self, pose_rate: float, marker_rate: float) -> None:
        rate = self.scene.world.physics_rate
        self._pose_every = max(1, round(rate / pose_rate))
        self._marker_every = max(1, round(rate / marker_rate)) if marker_rate > 0 else 0

    def _apply_parameters(self, params) -> None:
        """``ros2 param set`` of a live parameter takes effect at the next step (values checked already)."""
        values = {p.name: p.value for p in params}
        if "pose_rate" in values or "marker_rate" in values:
            self._apply_rates(values.get("pose_rate", self.get_parameter("pose_rate").value),
                              values.get("marker_rate", self.get_parameter("marker_rate").value))
        if "breaking_speed" in values:
            self.world.breaking_speed = float(values["breaking_speed"])
        if "hold_release_speed" in values:
            self.world.hold_release_speed = float(values["hold_release_speed"])
        if "cluster_min_shards" in values:
            self.world.cluster_min_shards = int(values["cluster_min_shards"])
        if "cluster_size" in values:
            self.world.cluster_size = float(values["cluster_size"])
        if "forecast" in values:
            self._forecast_on = bool(values["forecast"])
        if "forecast_horizon" in values:
            self._horizon = float(values["forecast_horizon"])
        if "real_time" in values:
            self._real_time = bool(values["real_time"])
            self._wall_start = time.monotonic() - self.world.time

    def start(self) -> None:
        self._thread.start()

    def stop(self) -> None:
        self._stop = True
        self._wake.set()
        if self._thread.is_alive():
            self._thread.join(30)
        self._gc_window.close()
        self.world.close()

    # -- callbacks (executor thread) ----------------------------------------------------------------
    def _on_set_parameters(self, params) -> SetParametersResult:
        for p in params:
            reason = refusal(p.name, p.value)
            if reason:
                self.get_logger().warning(f"rejected: {reason}")
                return SetParametersResult(successful=False, reason=reason)
        if hasattr(self, "world"):                  # not while the parameters are declared
            self._apply_parameters(params)
        return SetParametersResult(successful=True)

    def _on_shards(self, msg: ShardArray) -> None:
        with self._lock:
            known = msg.contact_id in self._waiting
            if known:
                self._arrived[msg.contact_id] = msg
                self._received.setdefault(msg.contact_id, time.monotonic())
        if known:
            self._wake.set()
        else:                                  # another client's answer, or one for a contact already finished
            self.get_logger().debug(f"ignored shards for unknown contact {msg.contact_id} (pane '{msg.pane_id}')")

    def _on_reset(self, _req, res):
        self._reset_requested = True
        res.success, res.message = True, "scene reset to its start"
        return res

    def _on_pause(self, _req, res):
        self._paused = True
        res.success, res.message = True, f"paused at {self.world.time:.4f} s"
        return res

    def _on_resume(self, _req, res):
        self._paused = False
        res.success, res.message = True, "resumed"
        return res

    def event(self, kind: str, at: float | None = None, **fields) -> None:
        """Publish one JSON event on ``sim_events`` stamped with the sim time ``at`` (s; default now)."""
        at = self.world.time if at is None else at
        self.events_pub.publish(String(data=json.dumps({"event": kind, "time": round(at, 6), **fields})))

    # -- the world thread ---------------------------------------------------------------------------
    def _run(self) -> None:
        try:
            self._loop()
        except Exception as exc:  # report, do not die silently
            self._gc_window.close()
            if self._stop or not self.context.ok():   # shutting down: publishers may be gone already
                return
            self.get_logger().error(f"world thread stopped: {type(exc).__name__}: {exc}")
            self.event("error", reason=str(exc))
            self.done.set()

    def _loop(self) -> None:
        gc.freeze()                                     # the scene and the world live on: out of full collections
        self._wall_start = time.monotonic()
        self.scene_pub.publish(scene_to_msg(self._scene_bodies, self.world.time))
        self.event("start", scene=self.scene.source, duration=self.scene.world.duration)
        while not self._stop:
            if self._reset_requested:
                self._reset_requested = False
                with self._lock:
                    self._waiting.clear()
                    self._arrived.clear()
                    self._received.clear()
                self._stages.clear()
                self._moving.clear()
                self._gc_window.close()
                self._reset_prefracture()
                self.world.reset()
                self._markers.clear()
                self._shard_sets.clear()
                self._energy_available = self._energy_max = self._energy_last = 0.0
                self._energy_swapped = (-1, 0.0)
                self.done.clear()
                self._wall_start = time.monotonic()
                self.scene_pub.publish(scene_to_msg(self._scene_bodies, self.world.time))
                self.event("reset")
                self._publish_poses()
            if self._paused or self.done.is_set():
                time.sleep(0.01)
                self._wall_start = time.monotonic() - self.world.time
                continue
            self.tick(self._real_time)
            with self._lock:
                pending = bool(self._waiting)
            if self.world.time >= self.scene.world.duration - 1e-12 and not pending:   # done: nothing left waiting
                self._report_moving()
                self._publish_poses()
                self.event("done", steps=self.world.steps, shards=self.world.shard_count(),
                           energy_available=self._energy_available, energy_max=self._energy_max,
                           energy_end=self._energy_last)
                self.done.set()

    def tick(self, real_time: bool = False) -> None:
        """One physics step and everything the node does with it: contacts, swaps, /clock, poses, markers."""
        world = self.world
        if self._moving:                               # the shards' first step starts now
            stepping, cpu = time.monotonic(), time.thread_time()
            for _, event in self._moving:
                event["stages"].setdefault("stepping", stepping)
                event["cpu"].setdefault("first_step", -cpu)
        contacts = world.step()
        if self._moving or self._announcing:
            self._report_moving()
        for contact in contacts:
            self._on_contact(contact, real_time)
        if real_time or self._waiting:
            self._swap_arrivals()
        self._forecast_step(real_time)
        if real_time:
            self._park_in_spare_time(world.time - (time.monotonic() - self._wall_start))
            ahead = world.time - (time.monotonic() - self._wall_start)
            if ahead > 0:
                time.sleep(ahead)
        self.clock_pub.publish(Clock(clock=stamp(world.time)))
        if world.steps % self._pose_every == 0:
            self._publish_poses()
        if self._marker_every and world.steps % self._marker_every == 0:
            self._publish_markers()

    def _publish_poses(self) -> None:
        read = self.world.read_poses()                   # every body's pose, read once for both
        if self._energy_available:                       # the energy budget, sampled at every pose message
            # at a swap's own step the swap measured it already (nothing moved since)
            known = self._energy_swapped if self._energy_swapped[0] == self.world.steps else None
            self._energy_last = known[1] if known is not None else self.world.energy(read=read)
            self._energy_max = max(self._energy_max, self._energy_last)
        ids, index, poses = self.world.shard_poses(read)
        imp_ids, imp_poses = self.world.impactor_poses()
        self.poses_pub.publish(poses_to_msg(self.world.time, ids, index, poses, imp_ids, imp_poses))

    def _publish_markers(self) -> None:
        if self.markers_pub.get_subscription_count() == 0 or not self._shard_sets:
            return
        for cid, shards in self._shard_sets.items():
            if cid not in self._markers:
                self._markers[cid] = shard_markers(shards)
        ids, index, poses = self.world.shard_poses()
        out = MarkerArray()
        for cid, i, pose in zip(ids.tolist(), index.tolist(), poses):
            m = self._markers[cid][i]
            m.header.stamp = stamp(self.world.time)
            m.pose.position.x, m.pose.position.y, m.pose.position.z = map(float, pose[:3])
            o = m.pose.orientation
            o.x, o.y, o.z, o.w = map(float, pose[3:])
            out.markers.append(m)
        self.markers_pub.publish(out)

    def _on_contact(self, contact, real_time: bool) -> None:
        world = self.world
        self._energy_swapped = (-1, 0.0)              # a bounce or a hold changes what a swap measured
        speed = float(abs(np.dot(contact.velocity, contact.normal)))
        self._void_on_parameter_change()
        forecast = world.forecast_for(contact)        # pre-fracture: the forecast of this contact, if it holds
        if not world.breaks(contact):
            if forecast is not None:
                world.discard(forecast)
            world.bounce(contact)
            self.event("bounce", pane=contact.pane.id, impactor=contact.impactor.id, speed=speed)
            return
        contact_id, seed = self._ids(contact.index)
        msg = contact_to_msg(contact, contact_id, seed)
        if forecast is not None:
            with self._lock:
                forecast.awaited = forecast.answer is None      # the contact waits as always; the answer counts
            if not forecast.awaited:
                self._forecasts.pop(contact_id, None)
                self._swap_forecast(contact, contact_id, msg, forecast, speed)
                return
        with self._lock:
            self._waiting[contact_id] = contact
        contact.published = time.monotonic()
        self._stages[contact_id] = {"detected": contact.published}
        timeout = self.get_parameter("swap_timeout").value
        deadline = time.monotonic() + timeout
        # a (re)started fracture node must be discovered first: someone hears contacts and someone sends shards
        self.get_logger().info(f"contact {contact_id}: waiting up to {timeout:g} s (swap_timeout) for shards on "
                               f"'{self.shards_sub.topic_name}' from a fracture node listening on "
                               f"'{self.contacts_pub.topic_name}'")
        while (self.contacts_pub.get_subscription_count() == 0 or self.shards_sub.get_publisher_count() == 0) \
                and time.monotonic() < deadline and not self._stop:
            time.sleep(0.01)
        if self._stop:
            return
        self.contacts_pub.publish(msg)
        self._stages[contact_id]["sent"] = time.monotonic()
        self.get_logger().info(f"contact {contact_id}: '{contact.impactor.id}' on '{contact.pane.id}' at "
                               f"{contact.time:.4f} s, {speed:.2f} m/s")
        self.event("contact", contact_id=contact_id, pane=contact.pane.id, impactor=contact.impactor.id,
                   contact_time=contact.time, speed=speed, point_world=contact.point_world.tolist())
        if real_time:
            world.hold(contact)
            contact.deadline = deadline
            contact.message = msg
            contact.resend = time.monotonic() + RESEND_INTERVAL
            return
        resend = time.monotonic() + RESEND_INTERVAL
        while not self._stop:
            with self._lock:
                arrived = self._arrived.pop(contact_id, None)
            if arrived is not None or time.monotonic() >= deadline:
                break
            if time.monotonic() >= resend:          # a fracture node that matched late (or restarted) missed it
                self.contacts_pub.publish(msg)
                resend = time.monotonic() + RESEND_INTERVAL
            self._wake.wait(0.05)
            self._wake.clear()
        self._finish(contact_id, contact, arrived, timeout)

    def _swap_arrivals(self) -> None:
        with self._lock:
            items = list(self._waiting.items())
        for contact_id, contact in items:
            with self._lock:
                arrived = self._arrived.pop(contact_id, None)
            if arrived is not None or time.monotonic() >= contact.deadline:
                self._finish(contact_id, contact, arrived, self.get_parameter("swap_timeout").value)
            elif time.monotonic() >= contact.resend:
                self.contacts_pub.publish(contact.message)
                contact.resend = time.monotonic() + RESEND_INTERVAL


def main(args=None) -> None:
    # SIGINT (and SIGTERM, made the same) raise KeyboardInterrupt here instead of rclpy shutting the context
    # down at once: the world thread is stopped first (it publishes), then the node and the context go; exit 0.
    rclpy.init(args=args, signal_handler_options=SignalHandlerOptions.NO)
    signal.signal(signal.SIGTERM, signal.default_int_handler)
    try:
        node = SimNode()
    except (SceneError, FractureError, UnknownParameterError, InvalidParameterTypeException,
            InvalidParameterValueException) as exc:
        print(f"glass_sim_node: {exc}", flush=True)
        rclpy.try_shutdown()
        raise SystemExit(2)
    executor = MultiThreadedExecutor(num_threads=2)
    executor.add_node(node)
    node.start()
    exit_when_done = node.get_parameter("exit_when_done").value
    try:
        while rclpy.ok():
            executor.spin_once(timeout_sec=0.1)
            if exit_when_done and node.done.is_set():
                for _ in range(40):                   # let the last messages go out
                    executor.spin_once(timeout_sec=0.05)
                break
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        node.stop()
        executor.shutdown()
        node.destroy_node()
        rclpy.try_shutdown()


if __name__ == "__main__":
    main()
