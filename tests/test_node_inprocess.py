"""The fracture node in this process, driven through an executor: service, topics, parameters."""

import math

import pytest
from glass_fracture_msgs_py.msg import ContactEvent, ShardArray
from glass_fracture_msgs_py.srv import Fracture
from rclpy.parameter import Parameter

from glass_fracture_node.contacts import contact_msg, pane_msg, rectangle
from glass_fracture_api import CrackFamily, Origin, pattern_from_msg, shards_from_msg
from glass_fracture_node.node import SHARDS_QOS, FractureNode

from conftest import fresh_domain
from rosutil import call, publish_until, ros_context, spin_until


@pytest.fixture
def rig():
    with ros_context(fresh_domain()) as (context, executor):
        node = FractureNode(context=context)
        client_node = __import__("rclpy").create_node("tester", context=context)
        executor.add_node(node)
        executor.add_node(client_node)
        client = client_node.create_client(Fracture, "fracture")
        yield node, client_node, client, executor
        node.destroy_node()
        client_node.destroy_node()


def request(contact=None, **overrides):
    req = Fracture.Request(contact=contact or contact_msg())
    req.override_names = list(overrides)
    req.override_values = [float(v) for v in overrides.values()]
    return req


def test_service_returns_shards_and_parameters(rig):
    node, _, client, executor = rig
    result = call(executor, client, request()).result
    assert result.success, result.reason
    data = shards_from_msg(result)
    assert len(data) > 20
    assert data.area.sum() == pytest.approx(1.0, rel=1e-9)
    assert data.mass.sum() == pytest.approx(2500 * 0.006, rel=1e-9)
    assert result.parameters.radials.origin == Origin.DERIVED
    assert result.parameters.speed_hat > 0


def test_per_request_override_and_back_to_derived(rig):
    node, _, client, executor = rig
    node.set_parameters([Parameter("radials", value=9)])
    r = call(executor, client, request()).result
    assert sum(f == CrackFamily.RADIAL for f, _ in pattern_from_msg(r.pattern)) == 9
    r = call(executor, client, request(radials=5)).result
    assert sum(f == CrackFamily.RADIAL for f, _ in pattern_from_msg(r.pattern)) == 5
    assert r.parameters.radials.origin == Origin.OVERRIDE
    r = call(executor, client, request(radials=math.nan)).result
    assert r.parameters.radials.origin == Origin.DERIVED


def test_parameters_reject_bad_values_and_change_nothing(rig):
    node, _, client, executor = rig
    results = node.set_parameters([Parameter("radials", value=-4)])
    assert not results[0].successful and "out of range" in results[0].reason
    results = node.set_parameters([Parameter("branch_chance", value="lots")])
    assert not results[0].successful and "not a number" in results[0].reason
    assert node.get_parameter("radials").value == "derived"
    assert node.set_parameters([Parameter("radial_scale", value=0.03)])[0].successful
    assert node.set_parameters([Parameter("radial_scale", value="derived")])[0].successful


def test_topic_contact_in_shards_out(rig):
    node, client_node, _, executor = rig
    got = []
    client_node.create_subscription(ShardArray, "shards", got.append, SHARDS_QOS)
    pub = client_node.create_publisher(ContactEvent, "contacts", 10)
    spin_until(executor, lambda: pub.get_subscription_count() > 0, 10)
    assert publish_until(executor, pub, contact_msg(contact_id=77), lambda: got, 30)
    assert got[0].contact_id == 77 and got[0].success


def test_bad_request_fails_on_the_wire(rig):
    node, _, client, executor = rig
    r = call(executor, client, request(bogus=1.0)).result
    assert not r.success and "unknown parameter" in r.reason
    r = call(executor, client, request(contact_msg(pane=pane_msg(rectangle(1, 1), material="nope")))).result
    assert not r.success and "nope" in r.reason
    assert call(executor, client, request()).result.success          # still serving


def test_glass_type_release_time_and_intact_panes_on_the_wire(rig):
    _, _, client, executor = rig
    tempered = contact_msg(pane=pane_msg(rectangle(0.3, 0.3), material="fully_tempered"), point=(0.0, 0.0))
    result = call(executor, client, request(tempered)).result
    assert result.success and result.parameters.glass_type == result.parameters.GLASS_TYPE_TEMPERED
    shards = shards_from_msg(result)
    assert len(shards.release_time) == len(shards) > 1000
    distance = (shards.centroid[:, 0] ** 2 + shards.centroid[:, 1] ** 2) ** 0.5
    assert max(abs(shards.release_time - distance / result.parameters.dicing_front_speed.value)) < 1e-12
    assert result.parameters.n50.origin == Origin.DERIVED
    assert result.parameters.dicing_energy > 6e3
    whole = call(executor, client, request(contact_msg(pane=pane_msg(rectangle(0.3, 0.3), material="polycarbonate")),
                                           breaking_speed=0.0))
    assert whole.result.success and len(whole.result.vertex_offsets) == 0
    assert "ductile polymer" in whole.result.reason
    assert whole.result.parameters.glass_type == whole.result.parameters.GLASS_TYPE_POLYMER_DUCTILE


def test_a_forecast_through_the_service_answers_its_contact_on_shards(rig):
    """Pre-fracture: a service request without overrides is kept; the same contact on `contacts` gets that answer
    on `shards` (the object kept, not a second computation); 1 mm off, or asked with an override, it does not."""
    node, client_node, client, executor = rig
    got = []
    client_node.create_subscription(ShardArray, "shards", got.append, SHARDS_QOS)
    pub = client_node.create_publisher(ContactEvent, "contacts", 10)
    spin_until(executor, lambda: pub.get_subscription_count() > 0, 10)
    forecast = call(executor, client, request(contact_msg(contact_id=81, seed=5))).result
    assert forecast.success
    computed = []
    submit = node.dispatcher.submit
    node.dispatcher.submit = lambda *a, **k: (computed.append(a[0]), submit(*a, **k))
    assert publish_until(executor, pub, contact_msg(contact_id=81, seed=5), lambda: got, 30)
    assert not computed and got[0].contact_id == 81
    assert list(got[0].vertex_offsets) == list(forecast.vertex_offsets)
    assert list(got[0].vertices) == list(forecast.vertices)
    call(executor, client, request(contact_msg(contact_id=82, seed=5), radials=7))
    assert publish_until(executor, pub, contact_msg(contact_id=82, seed=5), lambda: len(got) > 1, 30)
    call(executor, client, request(contact_msg(contact_id=83, seed=5)))
    assert publish_until(executor, pub, contact_msg(contact_id=83, seed=5, point=(0.051, 0.02)),
                         lambda: len(got) > 2, 30)
    assert len(computed) == 4      # each of these requests and its contact: computed apart
