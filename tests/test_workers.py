"""Fracture work in worker processes: the local pool and a Dask LocalCluster on loopback.

A worker killed in the middle of a burst loses nothing: every contact is answered exactly once, with
the same shards as in this process. Work past the time budget is cancelled by replacing its worker.
"""

import collections
import os
import signal
import threading

import numpy as np
import pytest
import rclpy
from glass_fracture_api import shards_from_msg
from glass_fracture_msgs_py.msg import ContactEvent, ShardArray
from rclpy.parameter import Parameter
from rclpy.qos import QoSProfile

from glass_fracture_node.contacts import contact_msg
from glass_fracture_node.core import run
from glass_fracture_node.node import SHARDS_QOS, FractureNode
from glass_fracture_node.dask_pool import DaskPool
from glass_fracture_node.workers import LocalPool, check_scheduler, warm_up
from glass_fracture_node.core.errors import FractureError

from conftest import fresh_domain, make_contact, wait_for
from rosutil import ros_context, spin_until

BURST = 20
#: A contact of a few hundred ms, so that a burst keeps every worker busy while one is killed.
BURST_OVERRIDES = {"radials": 40.0, "concentrics": 10.0}


class Collector:
    """Thread-safe record of every (job id, outcome) a pool answers."""

    def __init__(self):
        self.lock = threading.Lock()
        self.answers = []
        self.log = []

    def __call__(self, job_id, outcome):
        with self.lock:
            self.answers.append((job_id, outcome))

    def count(self):
        with self.lock:
            return len(self.answers)


def test_pool_results_equal_the_core_in_this_process(materials):
    got = Collector()
    pool = LocalPool(2, got)
    try:
        contacts = [make_contact(materials, seed=s, speed=8.0 + s) for s in range(4)]
        for i, c in enumerate(contacts):
            pool.submit(i, (c, {}))
        assert wait_for(lambda: got.count() == 4, 60)
    finally:
        pool.close()
    by_id = dict(got.answers)
    for i, c in enumerate(contacts):
        here = run(c)
        assert by_id[i].ok, by_id[i].reason
        assert by_id[i].pid != os.getpid()
        np.testing.assert_array_equal(by_id[i].result.shards.area, here.shards.area)
        assert by_id[i].result.shards.faces is None             # geometry stays in the worker


def test_pool_cancels_work_past_its_budget_and_replaces_the_worker(materials):
    got = Collector()
    pool = LocalPool(1, got, log=got.log.append)
    try:
        assert wait_for(lambda: len(pool.pids()) == 1, 30)
        before = pool.pids()
        huge = {"radials": 2000.0, "concentrics": 1000.0, "max_shards": 1e7}
        pool.submit(1, (make_contact(materials), huge), budget=0.5)
        pool.submit(2, (make_contact(materials), {}), budget=30.0)
        assert wait_for(lambda: got.count() == 2, 60)
        after = pool.pids()
    finally:
        pool.close()
    outcome = dict(got.answers)
    assert outcome[1].cancelled and not outcome[1].ok
    assert "time_budget = 0.5 s" in outcome[1].reason and "ran" in outcome[1].reason
    assert outcome[2].ok, outcome[2].reason                     # the replacement worker computes the next one
    assert before != after and outcome[2].pid == after[0]


def test_warm_up_fractures_every_flat_kind_it_tries():
    """The fork server's warm-up (glass_fracture_node.warm) must really fracture, or workers start cold."""
    assert warm_up() >= 0.0


def test_pool_is_ready_when_every_worker_is_up(materials):
    got = Collector()
    pool = LocalPool(2, got)
    try:
        assert pool.wait_ready(60)
        assert len(pool.pids()) == 2                 # up at once, not at the first job
        assert pool.wait_ready(0.0)                  # and it stays ready for a later caller
        pool.submit(0, (make_contact(materials), {}))
        assert wait_for(lambda: got.count() == 1, 60)
        outcome = got.answers[0][1]
        assert outcome.ok and outcome.pid in pool.pids() and outcome.started > 0
    finally:
        pool.close()


def test_scheduler_address_checked():
    assert check_scheduler(" tcp://127.0.0.1:8786 ") == "tcp://127.0.0.1:8786"
    assert check_scheduler("") == ""
    for bad in ("127.0.0.1:8786", "http://host:80", "tcp://host", "tcp://a b:1"):
        with pytest.raises(FractureError, match="scheduler"):
            check_scheduler(bad)


def test_unreachable_scheduler_answers_with_the_reason(materials):
    got = Collector()
    pool = DaskPool("tcp://127.0.0.1:9", got, connect_timeout=1.0)
    try:
        pool.submit(1, (make_contact(materials), {}))
        assert wait_for(lambda: got.count() == 1, 30)
    finally:
        pool.close()
    (job_id, outcome), = got.answers
    assert job_id == 1 and not outcome.ok and "tcp://127.0.0.1:9" in outcome.reason


# -- a worker killed mid-burst, through the node ------------------------------------------------------
def burst_through_node(parameters, kill_one):
    """Publish BURST contacts to an in-process node, kill one worker (``kill_one(node)``) once a few are
    answered; return {contact_id: [ShardArray, ...]} and the pool's log."""
    log = []
    with ros_context(fresh_domain()) as (context, executor):
        node = FractureNode(context=context, parameter_overrides=parameters)
        node.dispatcher._log = log.append
        node.dispatcher.pool._log = log.append
        peer = rclpy.create_node("burst_tester", context=context)
        executor.add_node(node)
        executor.add_node(peer)
        got = collections.defaultdict(list)
        burst_qos = QoSProfile(depth=100, reliability=SHARDS_QOS.reliability, durability=SHARDS_QOS.durability)
        peer.create_subscription(ShardArray, "shards", lambda m: got[m.contact_id].append(m), burst_qos)
        pub = peer.create_publisher(ContactEvent, "contacts", 100)
        try:
            assert spin_until(executor, lambda: pub.get_subscription_count() > 0 and
                              node.shards_pub.get_subscription_count() > 0, 30)
            node.overrides.update(BURST_OVERRIDES)
            for i in range(BURST):
                pub.publish(contact_msg(contact_id=1000 + i, seed=i + 1))
            assert spin_until(executor, lambda: len(got) >= 3, 60), "no answers before the kill"
            assert len(got) < BURST, "the burst ended before a worker could be killed"
            kill_one(node)
            spin_until(executor, lambda: len(got) == BURST, 90)
            spin_until(executor, lambda: False, 0.5)           # a duplicate would arrive now
        finally:
            node.destroy_node()
            peer.destroy_node()
    return got, log


def check_every_contact_answered_once(got, materials):
    assert sorted(got) == [1000 + i for i in range(BURST)]
    assert all(len(v) == 1 for v in got.values()), {k: len(v) for k, v in got.items() if len(v) != 1}
    for cid in (1000, 1000 + BURST - 1):
        msg = got[cid][0]
        assert msg.success, msg.reason
        here = run(make_contact(materials, seed=cid - 999, point=(0.05, 0.02)), BURST_OVERRIDES)
        np.testing.assert_allclose(shards_from_msg(msg).area, here.shards.area.astype(np.float32), rtol=1e-6)
    assert all(v[0].success for v in got.values()), [v[0].reason for v in got.values() if not v[0].success]


def test_local_worker_killed_mid_burst_loses_nothing(materials):
    killed = []

    def kill_one(node):
        pid = node.dispatcher.pool.pids()[0]
        os.kill(pid, signal.SIGKILL)
        killed.append(pid)

    got, log = burst_through_node([Parameter("workers", value=2)], kill_one)
    check_every_contact_answered_once(got, materials)
    assert any(f"worker {killed[0]} died" in line for line in log), log


def test_dask_worker_killed_mid_burst_loses_nothing(materials):
    distributed = pytest.importorskip("distributed")
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, host="127.0.0.1",
                                  dashboard_address=None, scheduler_port=0, silence_logs=40) as cluster:
        killed = []

        def kill_one(node):
            pids = node.dispatcher.pool.pids()
            assert len(pids) == 2
            pid = next(iter(pids.values()))
            os.kill(pid, signal.SIGKILL)
            killed.append(pid)

        got, _ = burst_through_node([Parameter("scheduler", value=cluster.scheduler_address)], kill_one)
    assert killed
    check_every_contact_answered_once(got, materials)


def test_workers_and_scheduler_apply_at_the_next_contact():
    with ros_context(fresh_domain()) as (context, executor):
        node = FractureNode(context=context, parameter_overrides=[Parameter("workers", value=2)])
        executor.add_node(node)
        got = []
        try:
            first = node.dispatcher.pool
            assert spin_until(executor, lambda: node._contacts_sub is not None, 30)
            assert first.size == 2 and len(first.pids()) == 2       # up before the node listens for contacts
            assert node.set_parameters([Parameter("workers", value=1)])[0].successful
            assert node.dispatcher._pool is first                       # replaced at the next contact, not now
            refused = node.set_parameters([Parameter("scheduler", value="localhost:8786")])[0]
            assert not refused.successful and "tcp://host:port" in refused.reason
            refused = node.set_parameters([Parameter("workers", value=0)])[0]
            assert not refused.successful and "workers" in refused.reason
            node._submit(contact_msg(contact_id=5), (), (), {}, got.append)
            assert node.dispatcher.pool.size == 1 and node.dispatcher.pool is not first
            assert spin_until(executor, lambda: got, 60)
            assert got[0].success, got[0].reason
            assert wait_for(lambda: not any(p for p in first.pids()), 10)   # the old pool, idle, is closed
        finally:
            node.destroy_node()
