"""The sim's lockstep bookkeeping: who must acknowledge which tick."""

from __future__ import annotations

from ronde.sim.node import Lockstep


def test_expected_members_gather_on_tick_zero() -> None:
    lockstep = Lockstep(expect={"vehicle", "supervisor"})
    lockstep.join("vehicle", -1)
    assert not lockstep.gathered()
    lockstep.join("supervisor", -1)
    assert not lockstep.gathered()
    lockstep.ack("vehicle", 0)
    lockstep.ack("supervisor", 0)
    assert lockstep.gathered()


def test_every_tick_member_holds_each_tick() -> None:
    lockstep = Lockstep(expect=set())
    lockstep.join("vehicle", 0)
    assert lockstep.ready(0)
    assert not lockstep.ready(1)
    lockstep.ack("vehicle", 1)
    assert lockstep.ready(1)
    assert lockstep.laggards(2) == ["vehicle"]


def test_a_member_of_every_n_ticks_is_waited_for_on_those_only() -> None:
    lockstep = Lockstep(expect=set())
    lockstep.join("supervisor", 0, every=2)
    assert lockstep.ready(1)  # tick 1 is not the supervisor's
    assert not lockstep.ready(2)
    lockstep.ack("supervisor", 2)
    assert lockstep.ready(3)
    assert not lockstep.ready(4)


def test_leaving_and_unknown_acks() -> None:
    lockstep = Lockstep(expect=set())
    lockstep.join("perception", 0)
    lockstep.ack("stranger", 5)
    assert "stranger" not in lockstep.acked
    lockstep.leave("perception")
    assert lockstep.ready(10)
