"""Both nodes as separate processes over DDS (launch-free): the break end to end, recording, faults."""

import json
import pathlib

import numpy as np
import pytest
import rclpy
import yaml
from glass_fracture_msgs_py.msg import SceneDescription, ShardArray, ShardPoses
from rosgraph_msgs.msg import Clock
from std_msgs.msg import String
from std_srvs.srv import Trigger
from visualization_msgs.msg import Marker, MarkerArray

from glass_fracture_node.launching import ros2_run, stop
from glass_fracture_node.node import SHARDS_QOS
from glass_sim_node.contact_sheet import read_bag
from glass_sim_node.exchange import read_timeline
from glass_sim_node.node import SCENE_QOS
from glass_sim_node.recording import BagRecorder
from glass_sim_node.world.floor import FLOOR_MARGIN

import bagcheck
from conftest import fresh_domain
from rosutil import call, ros_context, spin_until
from simutil import scene_dict

FRACTURE_PARAMS = "fracture_node:\n  ros__parameters:\n    radials: 8\n    concentrics: 2\n"


class Rig:
    """Processes started by this test (stopped by their handles) and a client node listening to events."""

    def __init__(self, tmp: pathlib.Path, domain: int, context, executor):
        self.tmp, self.domain, self.executor = tmp, domain, executor
        self.node = rclpy.create_node("sim_tester", context=context)
        executor.add_node(self.node)
        self.events: list[dict] = []
        self.node.create_subscription(String, "/sim_events", lambda m: self.events.append(json.loads(m.data)), 100)
        self.processes = []

    def fracture(self, name="fracture"):
        params = self.tmp / "fracture.yaml"
        params.write_text(FRACTURE_PARAMS)
        p = ros2_run("glass_fracture_node", "fracture_node", "--ros-args", "--params-file", str(params),
                     domain_id=self.domain, log_path=self.tmp / f"{name}.log")
        self.processes.append(p)
        return p

    def sim(self, scene: dict, *params: str, name="sim", ros_args=()):
        path = self.tmp / f"{name}.yaml"
        path.write_text(yaml.safe_dump(scene))
        args = ["--ros-args", *ros_args, "-p", f"scene:={path}"]
        for p in params:
            args += ["-p", p]
        proc = ros2_run("glass_sim_node", "sim_node", *args, domain_id=self.domain, log_path=self.tmp / f"{name}.log")
        self.processes.append(proc)
        return proc

    def wait_event(self, kind: str, timeout: float = 60.0, count: int = 1) -> list[dict]:
        ok = spin_until(self.executor, lambda: sum(e["event"] == kind for e in self.events) >= count, timeout)
        assert ok, f"no '{kind}' event in {timeout} s; got {[e['event'] for e in self.events]}"
        return [e for e in self.events if e["event"] == kind]

    def resume(self):
        client = self.node.create_client(Trigger, "/glass_sim_node/resume")
        assert call(self.executor, client, Trigger.Request(), timeout=60).success

    def close(self):
        for p in self.processes:
            stop(p)
        self.node.destroy_node()


@pytest.fixture
def rig(tmp_path):
    domain = fresh_domain()
    with ros_context(domain) as (context, executor):
        r = Rig(tmp_path, domain, context, executor)
        try:
            yield r
        finally:
            r.close()


def wait_subscribed(rig, topic, n=1, timeout=60):
    assert spin_until(rig.executor, lambda: rig.node.count_subscribers(topic) >= n, timeout), topic


def test_end_to_end_and_the_recording_reads_back(rig):
    live: list[ShardPoses] = []
    markers: list[MarkerArray] = []
    rig.node.create_subscription(ShardPoses, "/shard_poses", live.append, 1000)
    rig.node.create_subscription(MarkerArray, "/shard_markers", markers.append, 10)
    recorder = BagRecorder(rig.node, rig.tmp / "bag", qos={"/shards": SHARDS_QOS})
    rig.fracture()
    rig.sim(scene_dict(**{"world.duration": 0.8}), "start_paused:=true", "exit_when_done:=true", "marker_rate:=10.0")
    wait_subscribed(rig, "/contacts", 2)                         # the fracture node and the recorder
    assert spin_until(rig.executor, recorder.matched, 60)
    rig.resume()
    swap = rig.wait_event("swap")[0]
    done = rig.wait_event("done")[0]
    # the world ran far ahead of real time: let this process take every tick still queued
    assert spin_until(rig.executor, lambda: recorder.counts.get("/clock", 0) >= done["steps"], 60)
    recorder.close()
    assert swap["momentum_error"] < 0.01 and done["shards"] == swap["shards"] > 5
    stages = swap["stages"]                                     # contact -> shards moving, stage by stage
    assert list(stages) == ["sent", "answered", "queued", "convert", "build", "handover", "first_step"]
    assert min(stages.values()) >= 0 and stages["build"] > 0 and stages["first_step"] > 0
    assert sum(stages.values()) == pytest.approx(swap["latency"], abs=1e-6)
    for name in ("build", "first_step"):                        # the world thread's CPU time, within the wall time
        assert 0 < swap["cpu"][name] <= stages[name] + 1e-3
    if swap["forecast"]:                                        # pre-fracture: answered ahead of the contact
        assert swap["forecast_lead"] > 0 and swap["fracture_seconds"] > stages["answered"]
    else:
        assert 0 < swap["fracture_seconds"] < stages["answered"]   # the fracture node's compute, inside the answer

    budget = bagcheck.read(rig.tmp / "bag")                     # rosbags and numpy only, no project code
    print("BAGCHECK", budget["available"], budget["energies"].max(), budget["lowest"], budget["lowest_mesh"],
          len(budget["energies"]))
    assert len(budget["energies"]) > 20 and budget["shards"] == swap["shards"]
    # the floor at every pose message: no collision piece's corner more than the shards' collision margin below it
    assert budget["pieces"] and budget["lowest"] >= -FLOOR_MARGIN - 1e-6, budget["lowest"]   # float32 corners
    assert budget["energies"].max() <= 1.01 * budget["available"]
    assert budget["available"] == pytest.approx(swap["energy_available"], rel=0.01)

    rec = read_bag(rig.tmp / "bag")                             # rosbags' own reader and deserializer
    ids = {c.contact_id for c in rec.contacts}
    assert ids == {swap["contact_id"]}
    served = [s for s in rec.shards if s.contact_id == swap["contact_id"]]
    assert served and served[0].success and len(served[0].vertex_offsets) == swap["shards"]
    assert rec.clock and rec.clock[-1] == pytest.approx(0.8, abs=1e-9)
    final = rec.poses[-1][1]
    assert len(final.shard_index) == swap["shards"]
    last_live = live[-1]
    assert np.array_equal(np.asarray(final.poses), np.asarray(last_live.poses))
    z = np.asarray(final.poses).reshape(-1, 7)[:, 2]
    assert z.min() < 0.9                                       # shards fell from the 1 m high pane
    assert markers and len(markers[-1].markers) == swap["shards"]
    shown = markers[-1].markers[0]
    assert shown.type == Marker.TRIANGLE_LIST and len(shown.points) == len(shown.colors) > 0
    assert len({(c.r, c.g, c.b) for m in markers[-1].markers for c in m.colors}) == 2   # crack faces differ
    timeline = read_timeline(rig.tmp / "bag")                  # /scene: every body in its own shape
    assert {t.extras.get("body_id") for t in timeline.role("static")} == {"ground"}
    assert not any("sphere" in note for note in timeline.notes), timeline.notes


def test_the_sim_keeps_every_answer_the_fracture_node_keeps():
    """A burst of ShardArrays the fracture node's writer keeps (depth 32) is not lost at the sim's reader."""
    from glass_sim_node.node import SHARDS_QOS as READER
    assert READER.depth >= SHARDS_QOS.depth and READER.durability == SHARDS_QOS.durability
    assert READER.reliability == SHARDS_QOS.reliability


def test_no_fracture_node_pane_stays_whole(rig):
    proc = rig.sim(scene_dict(**{"world.duration": 0.3}), "swap_timeout:=1.0", "start_paused:=true")
    rig.resume()
    timeout = rig.wait_event("timeout")[0]
    assert timeout["pane"] == "window"
    done = rig.wait_event("done")[0]
    assert done["shards"] == 0 and not any(e["event"] == "swap" for e in rig.events)
    assert proc.poll() is None
    assert "stays whole" in (rig.tmp / "sim.log").read_text()


def two_pane_scene():
    data = scene_dict(**{"world.duration": 5.0, "world.gravity": [0, 0, 0]})
    second = dict(data["panes"][0], id="window2", pose={"position": [3.0, 0, 1.0], "rpy": [1.5707963267948966, 0, 0]})
    data["panes"].append(second)
    data["impactors"].append({"id": "ball2", "shape": "sphere", "radius": 0.03, "mass": 0.15,
                              "pose": {"position": [3.02, -15.0, 1.01]}, "velocity": [0, 5.0, 0]})   # breaks it
    return data


def test_fracture_node_killed_and_restarted_next_contact_is_served(rig):
    first = rig.fracture("fracture1")
    rig.sim(two_pane_scene(), "real_time:=true", "swap_timeout:=20.0", "start_paused:=true", "marker_rate:=0.0")
    wait_subscribed(rig, "/contacts", 1)
    rig.resume()
    rig.wait_event("swap", timeout=60)
    first.kill()                                                # a crash, not a clean shutdown
    first.wait(10)
    rig.fracture("fracture2")
    swaps = rig.wait_event("swap", timeout=60, count=2)
    assert {s["pane"] for s in swaps} == {"window", "window2"}


def test_shards_for_an_unknown_contact_are_ignored_at_debug_level(rig):
    """Another client's answer (or one for a finished contact) is ignored quietly: a debug line, no warning."""
    proc = rig.sim(scene_dict(**{"world.duration": 0.3, "world.gravity": [0, 0, 0],
                                 "impactors.0.velocity": [0, 0.1, 0]}), "start_paused:=true",
                   ros_args=("--log-level", "glass_sim_node:=debug"))
    pub = rig.node.create_publisher(ShardArray, "/shards", SHARDS_QOS)
    assert spin_until(rig.executor, lambda: pub.get_subscription_count() > 0, 60)
    pub.publish(ShardArray(contact_id=987654321, success=True, pane_id="window"))
    log = rig.tmp / "sim.log"
    assert spin_until(rig.executor, lambda: "unknown contact 987654321" in log.read_text(), 30)
    line = next(x for x in log.read_text().splitlines() if "unknown contact 987654321" in x)
    assert line.startswith("[DEBUG]"), line
    rig.resume()
    rig.wait_event("done")
    assert proc.poll() is None


def test_pause_resume_reset(rig):
    clock: list[float] = []
    rig.node.create_subscription(Clock, "/clock", lambda m: clock.append(m.clock.sec + 1e-9 * m.clock.nanosec), 100)
    rig.sim(scene_dict(**{"world.duration": 1000.0, "world.gravity": [0, 0, 0], "impactors.0.velocity": [0, 0.01, 0]}),
            "real_time:=true", "start_paused:=true")
    rig.resume()
    assert spin_until(rig.executor, lambda: clock and clock[-1] > 0.3, 30)
    scenes: list[SceneDescription] = []            # joins after the start: the description is kept for it
    rig.node.create_subscription(SceneDescription, "/scene", scenes.append, SCENE_QOS)
    assert spin_until(rig.executor, lambda: scenes, 30)
    assert list(scenes[0].body_ids) == ["window", "ball", "ground"] and list(scenes[0].roles) == [0, 1, 3]
    pause = rig.node.create_client(Trigger, "/glass_sim_node/pause")
    assert call(rig.executor, pause, Trigger.Request()).success
    spin_until(rig.executor, lambda: False, 0.3)
    held = clock[-1]
    spin_until(rig.executor, lambda: False, 0.5)
    assert clock[-1] == held                                   # time stands still while paused
    rig.resume()
    assert spin_until(rig.executor, lambda: clock[-1] > held + 0.2, 30)
    reset = rig.node.create_client(Trigger, "/glass_sim_node/reset")
    assert call(rig.executor, reset, Trigger.Request()).success
    rig.wait_event("reset")
    assert spin_until(rig.executor, lambda: clock[-1] < held, 30)
    assert spin_until(rig.executor, lambda: len(scenes) == 2, 30)      # described again after the reset


@pytest.mark.parametrize("change,fragment", [
    ("missing", "missing key 'thickness'"), ("type", "'mass'"), ("material", "unobtainium"),
    ("inside", "starts inside"),
])
def test_bad_scene_exits_with_code_2(tmp_path, change, fragment):
    data = scene_dict()
    if change == "missing":
        del data["panes"][0]["thickness"]
    elif change == "type":
        data["impactors"][0]["mass"] = "heavy"
    elif change == "material":
        data["panes"][0]["material"] = "unobtainium"
    else:
        data["impactors"][0]["pose"] = {"position": [0.0, 0.0, 1.0]}
    path = tmp_path / "bad.yaml"
    path.write_text(yaml.safe_dump(data))
    proc = ros2_run("glass_sim_node", "sim_node", "--ros-args", "-p", f"scene:={path}", domain_id=fresh_domain(),
                    log_path=tmp_path / "log.txt")
    try:
        code = proc.wait(60)
    finally:
        stop(proc)
    assert code == 2
    assert fragment in (tmp_path / "log.txt").read_text()


def test_slow_ball_bounces_off_a_pane_the_fracture_node_leaves_whole(rig):
    rig.fracture()
    rig.sim(scene_dict(**{"world.duration": 0.4, "world.gravity": [0, 0, 0], "impactors.0.velocity": [0, 1.0, 0],
                          "impactors.0.pose.position": [0.02, -0.05, 1.01]}), "start_paused:=true")
    wait_subscribed(rig, "/contacts", 1)
    rig.resume()
    hold = rig.wait_event("hold")[0]
    assert hold["pane"] == "window" and hold["speed"] < hold["breaking_speed"]
    assert "below breaking_speed" in hold["reason"]
    done = rig.wait_event("done")[0]
    assert done["shards"] == 0 and not any(e["event"] == "swap" for e in rig.events)
