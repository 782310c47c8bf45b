"""Joining the sim's lockstep, through real processes: `ronde sim` on the demo building and
ronde Nodes in its members' places.

A join sent again by the session that holds the name (its reply was late, as on a loaded
machine, and the member asked again) changes nothing: the member's answer to tick 0, which
places the vehicle, still counts. A process that takes over a member's name from one that
went without leaving (killed) while the sim is paced on the wall clock is told the first
tick whose batch is its own: the batches before it, sent to the one it replaces, it drops
rather than answers, and the sim refuses none of its answers; a leave from the one it
replaces, late, does not take it out.
"""

from __future__ import annotations

import math
import time
from pathlib import Path

import pytest

from ronde import wire
from ronde.bus import peer_options
from ronde.demo import DEMO_BUILDING
from ronde.launch import Launch
from ronde.node import Node
from ronde.vehicle import protocol

pytestmark = pytest.mark.processes

SIM = ["sim", "--places", str(DEMO_BUILDING), "--start", "corridor-2"]
PLACED = (5.0, 2.0, 0.5)  # where the member says the vehicle was put
WAIT = 30.0  # wall s for what a loaded machine may be slow to bring


def _ask(node: Node, request: wire.LockstepRequest) -> wire.Reply:
    """The sim's reply to a lockstep request, asking until one comes."""
    deadline = time.monotonic() + WAIT
    while time.monotonic() < deadline:
        for payload in node.get(node.keys.lockstep, wire.encode(request), timeout=1.0):
            reply = wire.decode(payload, wire.Reply)
            assert reply.ok, reply.error
            return reply
        time.sleep(0.05)
    raise AssertionError(f"the sim never answered {request}")


def _next(node: Node, batches: list[wire.Batch]) -> wire.Batch:
    """The next batch the node's loop takes from its subscription."""
    deadline = time.monotonic() + WAIT
    while not batches:
        assert time.monotonic() < deadline, "no batch came"
        node.run_once(0.05)
    return batches.pop(0)


def _batches(node: Node) -> list[wire.Batch]:
    """Every batch on the node's key, as its loop takes them, whoever they were sent to."""
    batches: list[wire.Batch] = []
    key = node.keys.batch(node.name)
    node.subscribe(key, {key: lambda payload: batches.append(wire.decode(payload, wire.Batch))})
    return batches


def _refused(log: Path) -> list[str]:
    return [line for line in log.read_text().splitlines() if "rejected" in line]


@pytest.mark.timeout(120)
def test_a_join_sent_again_by_its_session_keeps_the_answer_to_tick_0(tmp_path: Path) -> None:
    with Launch(log_dir=tmp_path) as launch:
        launch.start("sim", [*SIM, "--expect", "placer"], hub=True)
        with Node("placer", "r1", peer_options(connect=(launch.hub,))) as node:
            batches = _batches(node)
            join = wire.LockstepRequest(
                op="join", node="placer", wants=["pose"], session=node.peers()[0]
            )
            assert _ask(node, join).first == 0
            assert _next(node, batches).tick == 0
            assert _ask(node, join).first == 0  # the same join again: its reply was lost
            node.ack(0, commands=[protocol.reset_pos(PLACED)])
            after = _next(node, batches)
        assert launch.stop() == {"sim": 0}
    assert after.tick == 1
    assert [(r.ok, r.command) for r in after.replies] == [(True, "ResetPos")]
    assert after.poses and math.dist((after.poses[0].x, after.poses[0].y), PLACED[:2]) < 0.01
    assert _refused(tmp_path / "sim.log") == []


@pytest.mark.timeout(120)
def test_a_replacement_is_told_its_first_tick_and_the_batches_before_it_are_not_its(
    tmp_path: Path,
) -> None:
    with Launch(log_dir=tmp_path) as launch:
        launch.start("sim", [*SIM, "--realtime", "5"], hub=True)
        with Node("placer", "r1", peer_options(connect=(launch.hub,))) as gone:
            assert gone.join_lockstep()
            assert gone.next_batch() is not None
            session_gone = gone.peers()[0]
        # it went without leaving, as a killed process does; the sim still sends it batches
        with Node("placer", "r1", peer_options(connect=(launch.hub,))) as node:
            batches = _batches(node)
            stale = [_next(node, batches) for _ in range(3)]  # sent to the one gone
            join = wire.LockstepRequest(op="join", node="placer", session=node.peers()[0])
            first = _ask(node, join).first
            assert first is not None and first > max(b.tick for b in stale)
            late = wire.LockstepRequest(op="leave", node="placer", session=session_gone)
            assert _ask(node, late).command == "leave"  # ignored: it holds the name no more
            while (batch := _next(node, batches)).tick < first:
                pass  # sent before the join was carried out
            node.ack(batch.tick, commands=["GetEstPos"])
            replies = []  # in the batch after the cycle the answer came in time for
            while not replies:
                replies = [(r.ok, r.command) for r in _next(node, batches).replies]
            assert replies == [(True, "GetEstPos")]
        assert launch.stop() == {"sim": 0}
    assert _refused(tmp_path / "sim.log") == []


@pytest.mark.timeout(120)
def test_a_replacement_node_drops_the_batches_sent_to_the_one_it_replaces(
    tmp_path: Path,
) -> None:
    """Replaced ten times over at 50x on the wall clock, some batches meant for the process
    gone reach the next: each node answers only its own, and the sim refuses none. (Each
    goes once the sim has taken its answers: the reply to the last one's command has come
    back. An answer of the process gone that came after its replacement's join would be
    refused, rightly.)"""
    with Launch(log_dir=tmp_path) as launch:
        launch.start("sim", [*SIM, "--realtime", "50"], hub=True)
        answered = []
        for _ in range(10):
            with Node("placer", "r1", peer_options(connect=(launch.hub,))) as node:
                assert node.join_lockstep()
                for commands in ([], [], [], [], ["GetEstPos"]):
                    batch = node.next_batch()
                    assert batch is not None
                    node.ack(batch.tick, commands=commands)
                    answered.append(batch.tick)
                while not batch.replies:
                    batch = node.next_batch()
                    assert batch is not None
        assert launch.stop() == {"sim": 0}
    assert _refused(tmp_path / "sim.log") == []
    assert answered == sorted(answered)
