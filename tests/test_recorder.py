"""`ronde record`'s stamps: a live network's samples on their sim time, set on the wall
clock of the moment each robot's run was first heard, and set again for a new run."""

from __future__ import annotations

from ronde.recorder import Stamps, sim_time

S = 1_000_000_000  # ns


def test_the_sim_time_a_payload_carries() -> None:
    assert sim_time(b'{"v": 1, "t": 12.5, "tick": 3}') == 12.5
    assert sim_time(b'{"v": 1, "node": "supervisor", "tick": 3}') is None
    assert sim_time(b"[1, 2]") is None
    assert sim_time(b"\xff garbage") is None
    assert sim_time(b'{"t": "soon"}') is None


def test_samples_are_stamped_on_their_sim_time_from_when_the_run_was_first_heard() -> None:
    stamps = Stamps(start_ns=1000 * S)
    # the recorder joins 5 s after it started, the run being at sim time 100 s
    assert stamps.stamp("ronde/r1/sim/clock", b'{"t": 100.0}', 1005 * S) == (5.0, "r1")
    # a sample heard late (the recorder was busy) keeps its sim time
    assert stamps.stamp("ronde/r1/sim/clock", b'{"t": 100.5}', 1009 * S) == (5.5, None)
    # one that carries none takes its robot's last; one of no robot, the wall clock
    assert stamps.stamp("ronde/r1/sim/ack/supervisor", b'{"tick": 2}', 1009 * S) == (5.5, None)
    assert stamps.stamp("elsewhere/a/b/c", b'{"t": 3.0}', 1009 * S) == (9.0, None)
    assert stamps.stamp("ronde/r1/sim/clock", b"garbage", 1009 * S) == (5.5, None)
    # another robot has its own clock
    assert stamps.stamp("ronde/r2/sim/clock", b'{"t": 0.0}', 1010 * S) == (10.0, "r2")


def test_a_robots_sim_time_going_back_is_a_new_run_set_on_the_wall_clock_again() -> None:
    stamps = Stamps(start_ns=0)
    assert stamps.stamp("ronde/r1/sim/clock", b'{"t": 0.0}', 2 * S) == (2.0, "r1")
    assert stamps.stamp("ronde/r1/sim/clock", b'{"t": 480.0}', 14 * S) == (482.0, None)
    # within NEW_RUN, a sample heard out of order is no new run
    assert stamps.stamp("ronde/r1/sim/events", b'{"t": 479.5}', 14 * S) == (481.5, None)
    assert stamps.stamp("ronde/r1/sim/clock", b'{"t": 0.0}', 30 * S) == (30.0, "r1")
