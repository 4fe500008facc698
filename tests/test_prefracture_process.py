"""Pre-fracture with both nodes as processes over DDS: the forecast's answer on the wire, and a fracture node that
dies once it has answered."""

from glass_fracture_msgs_py.msg import ContactEvent, ShardArray
from std_srvs.srv import Trigger

from glass_fracture_node.launching import stop
from glass_fracture_node.node import SHARDS_QOS

import test_sim_process
from rosutil import call, spin_until
from simutil import scene_dict
from test_sim_process import wait_subscribed

rig = test_sim_process.rig            # the fixture: both nodes as processes, a client node hearing events

#: the ball 1.8 s of flight from the pane (18 m at 10 m/s, lobbed to arrive at its height), inside the sim's 2 s
#: forecast horizon: time for the forecast's answer in real time on a busy machine
FAR = {"impactors.0.pose": {"position": [0.02, -18.0, 1.01]}, "impactors.0.velocity": [0, 10, 8.83]}
#: real time: 3.5 s of flight (35 m, lobbed) inside a 4 s horizon. A request sent before the sim has discovered the
#: service is lost and sent again a second later; on a loaded machine that and the answer took more than 1.8 s
FARTHER = {"impactors.0.pose": {"position": [0.02, -35.0, 1.01]}, "impactors.0.velocity": [0, 10, 17.17],
           "world.duration": 3.9}
HORIZON = "forecast_horizon:=4.0"



def _listen(rig):
    contacts, shards = [], []
    rig.node.create_subscription(ContactEvent, "/contacts", contacts.append, 10)
    rig.node.create_subscription(ShardArray, "/shards", shards.append, SHARDS_QOS)
    return contacts, shards


def test_a_forecast_swap_in_lockstep_and_its_contact_answered_once_on_shards(rig):
    """Lockstep: the world waits at the forecast, parks every body, and swaps at the contact without waiting; the
    contact still goes out on `contacts`, and the fracture node answers it on `shards` from the forecast's answer:
    one ShardArray with the swap's shards. The ContactEvent goes out once the shards took their first step (the
    swap waits for nothing), and its `contact` event, stamped with the contact's step, comes before `swap`."""
    contacts, shards = _listen(rig)
    rig.fracture()
    rig.sim(scene_dict(**{**FAR, "world.duration": 2.0}), "start_paused:=true")     # stays up: resume may be re-sent
    wait_subscribed(rig, "/contacts", 2)
    rig.resume()
    asked = rig.wait_event("forecast")[0]
    swap = rig.wait_event("swap")[0]
    rig.wait_event("done")
    assert spin_until(rig.executor, lambda: shards and contacts, 30)
    assert swap["forecast"] and swap["contact_id"] == asked["contact_id"] == contacts[0].contact_id
    assert swap["parked"] == swap["shards"] > 5 and swap["forecast_lead"] > 0
    assert swap["stages"]["answered"] < 0.05 and swap["momentum_error"] < 1e-9
    assert len(shards) == 1 and shards[0].contact_id == swap["contact_id"]
    assert len(shards[0].vertex_offsets) == swap["shards"]
    assert not [e for e in rig.events if e["event"] in ("forecast_void", "timeout")]
    kinds = [e["event"] for e in rig.events]
    contact = rig.events[kinds.index("contact")]
    assert kinds.index("contact") < kinds.index("swap") and contact["forecast"]
    assert contact["time"] == swap["time"] and swap["stages"]["sent"] == 0.0


def test_a_fracture_node_that_dies_after_the_forecast_does_not_break_the_sim(rig):
    rig.fracture()
    rig.sim(scene_dict(**FARTHER), "start_paused:=true", "real_time:=true", HORIZON)
    wait_subscribed(rig, "/contacts", 1)
    assert spin_until(rig.executor, lambda: any(n == "/fracture" for n, _ in rig.node.get_service_names_and_types()),
                      60)
    rig.resume()
    answered = rig.wait_event("forecast_answered")[0]
    assert not any(e["event"] == "contact" for e in rig.events)   # the forecast's answer came ahead of the contact
    stop(rig.processes[0])                                      # the fracture node goes
    swap = rig.wait_event("swap", timeout=30)[0]
    assert swap["forecast"] and swap["contact_id"] == answered["contact_id"] and swap["shards"] == answered["shards"]
    assert swap["momentum_error"] < 1e-9
    assert not [e for e in rig.events if e["event"] in ("timeout", "error", "fracture_failed")]


def test_a_parameter_set_after_the_forecast_voids_it_and_the_contact_gets_the_new_value(rig):
    """`ros2 param set /fracture_node radials 7` between the forecast's answer and the contact: the forecast goes
    (its shards were made with the old value), and the swap's shards are the ones with 7 radials, on `shards`."""
    from rcl_interfaces.msg import Parameter as ParameterMsg, ParameterType, ParameterValue
    from rcl_interfaces.srv import SetParameters

    _, shards = _listen(rig)
    rig.fracture()
    rig.sim(scene_dict(**FARTHER), "start_paused:=true", "real_time:=true", HORIZON)
    wait_subscribed(rig, "/contacts", 1)
    setter = rig.node.create_client(SetParameters, "/fracture_node/set_parameters")
    assert setter.wait_for_service(timeout_sec=60)
    rig.resume()
    rig.wait_event("forecast_answered")
    # paused between the answer and the contact, so that a loaded machine cannot let the ball arrive first: the
    # parameter event reaches the sim while it waits, and its next step voids the forecast
    pause = rig.node.create_client(Trigger, "/glass_sim_node/pause")
    assert call(rig.executor, pause, Trigger.Request(), timeout=60).success
    assert not any(e["event"] == "contact" for e in rig.events)
    value = ParameterValue(type=ParameterType.PARAMETER_INTEGER, integer_value=7)
    future = setter.call_async(SetParameters.Request(parameters=[ParameterMsg(name="radials", value=value)]))
    assert spin_until(rig.executor, future.done, 30) and future.result().results[0].successful
    spin_until(rig.executor, lambda: False, 1.0)                # the parameter event's way to the sim
    rig.resume()
    void = rig.wait_event("forecast_void")[0]
    assert "parameters of /fracture_node changed" in void["reason"]
    swap = rig.wait_event("swap", timeout=30)[0]
    assert spin_until(rig.executor, lambda: any(s.contact_id == swap["contact_id"] for s in shards), 30)
    answer = next(s for s in shards if s.contact_id == swap["contact_id"])
    assert answer.parameters.radials.value == 7 and len(answer.vertex_offsets) == swap["shards"]
    assert swap["momentum_error"] < 1e-9
