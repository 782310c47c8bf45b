"""The sim's lockstep bookkeeping: who gets a batch on which tick, and when the sim may go on."""

from __future__ import annotations

import pytest

from ronde import wire
from ronde.sim.lockstep import Lockstep, Member


def _names(lockstep: Lockstep, tick: int) -> list[str]:
    return [m.name for m in lockstep.due(tick)]


def _send(lockstep: Lockstep, tick: int) -> list[str]:
    due = lockstep.due(tick)
    for member in due:
        lockstep.sent(member, tick)
    return [m.name for m in due]


def _percept(x: float) -> wire.PerceptionEvent:
    return wire.PerceptionEvent(t=0.0, kind="obstacle", x=x, y=0.0)


def test_members_get_batches_on_their_cadence_from_their_first_tick() -> None:
    lockstep = Lockstep()
    lockstep.join(Member("perception", every=3, lag=3))
    lockstep.join(Member("supervisor", every=2, lag=2))
    assert _send(lockstep, 0) == ["perception", "supervisor"]
    for member in ("perception", "supervisor"):
        lockstep.acked(wire.Ack(node=member, tick=0))
    assert [_send(lockstep, tick) for tick in range(1, 6)] == [
        [],
        ["supervisor"],
        ["perception"],
        ["supervisor"],
        [],
    ]
    assert not lockstep.ready(6)  # in lockstep, tick 6 waits for their answers


def test_the_vehicle_waits_only_for_commands_due_by_its_cycle() -> None:
    lockstep = Lockstep()
    lockstep.join(Member("perception", every=3, lag=3))
    _send(lockstep, 0)
    assert not lockstep.ready(3)  # its answer to tick 0 takes effect before cycle 3
    assert lockstep.ready(2)
    assert lockstep.laggards(3) == ["perception"]
    lockstep.acked(wire.Ack(node="perception", tick=0))
    assert lockstep.ready(3) and lockstep.laggards(3) == []


def test_a_lag_longer_than_the_cadence_leaves_batches_outstanding() -> None:
    """Every 3 ticks, lag 6: the batch of tick 6 goes out before the answer to tick 3, and
    the sim waits only at the cycle that answer takes effect by."""
    lockstep = Lockstep()
    lockstep.join(Member("perception", every=3, lag=6))
    _send(lockstep, 0)
    lockstep.acked(wire.Ack(node="perception", tick=0))
    assert [tick for tick in range(1, 10) if _send(lockstep, tick)] == [3, 6, 9]
    assert lockstep.ready(8) and not lockstep.ready(9)  # tick 3's answer is due by cycle 9
    lockstep.acked(wire.Ack(node="perception", tick=3))
    assert lockstep.ready(11) and lockstep.laggards(12) == ["perception"]
    lockstep.acked(wire.Ack(node="perception", tick=6))
    lockstep.acked(wire.Ack(node="perception", tick=9))
    lockstep.join(Member("supervisor", every=2, lag=5))
    _send(lockstep, 10)
    lockstep.acked(wire.Ack(node="supervisor", tick=10, wake=11))
    assert _names(lockstep, 11) == [] and _names(lockstep, 12) == ["perception", "supervisor"]


def test_a_member_woken_when_it_asks_and_never_before_its_lag() -> None:
    lockstep = Lockstep()
    lockstep.join(Member("supervisor", every=2, lag=2))
    _send(lockstep, 0)
    lockstep.acked(wire.Ack(node="supervisor", tick=0, wake=7))
    assert [tick for tick in range(1, 12) if _names(lockstep, tick)] == [7, 8, 9, 10, 11]
    _send(lockstep, 7)
    lockstep.acked(wire.Ack(node="supervisor", tick=7, wake=1))  # asks for the past
    assert _names(lockstep, 8) == [] and _names(lockstep, 9) == ["supervisor"]


def test_percepts_are_forwarded_from_their_tick_plus_the_reporters_lag() -> None:
    lockstep = Lockstep()
    lockstep.join(Member("perception", every=3, lag=3))
    lockstep.join(Member("supervisor", every=2, lag=2, wants=frozenset({"pose", "percepts"})))
    _send(lockstep, 0)
    lockstep.acked(wire.Ack(node="perception", tick=0))
    lockstep.acked(wire.Ack(node="supervisor", tick=0, wake=100))
    _send(lockstep, 3)
    lockstep.acked(wire.Ack(node="perception", tick=3, percepts=[_percept(1.0), _percept(2.0)]))
    assert [_names(lockstep, tick) for tick in (4, 5)] == [[], []]
    supervisor = lockstep.members["supervisor"]
    assert lockstep.percepts_for(supervisor, 5) == []
    assert _names(lockstep, 6) == ["perception", "supervisor"]
    assert [p.x for p in lockstep.percepts_for(supervisor, 6)] == [1.0, 2.0]
    assert lockstep.percepts_for(supervisor, 6) == []


def test_acks_of_no_batch_owed_are_refused_and_change_nothing() -> None:
    lockstep = Lockstep()
    lockstep.join(Member("perception", every=3, lag=3))
    _send(lockstep, 0)
    for ack in (wire.Ack(node="stranger", tick=0), wire.Ack(node="perception", tick=5)):
        with pytest.raises(wire.WireError):
            lockstep.acked(ack)
    assert not lockstep.ready(3)
    lockstep.acked(wire.Ack(node="perception", tick=0))
    with pytest.raises(wire.WireError, match="expected None"):
        lockstep.acked(wire.Ack(node="perception", tick=0))


def test_the_run_ends_when_every_ending_member_is_done_by_the_tick_its_lag_names() -> None:
    lockstep = Lockstep()
    assert not lockstep.finished(0)
    lockstep.join(Member("r1-supervisor", every=2, lag=2, ends=True))
    lockstep.join(Member("perception", every=3, lag=3))
    _send(lockstep, 0)
    lockstep.acked(wire.Ack(node="r1-supervisor", tick=0))
    assert not lockstep.finished(2)
    _send(lockstep, 2)
    lockstep.acked(wire.Ack(node="r1-supervisor", tick=2, done=True))
    assert not lockstep.finished(3)  # heard early, while the sim ran tick 3: not yet
    assert lockstep.finished(4)  # the tick by which the sim is sure to have heard it
    assert "r1-supervisor" not in _names(lockstep, 4)


def test_a_member_that_leaves_holds_nothing_up() -> None:
    lockstep = Lockstep()
    lockstep.join(Member("perception", every=3, lag=3))
    _send(lockstep, 0)
    lockstep.leave("perception")
    assert lockstep.ready(100) and lockstep.due(3) == []
