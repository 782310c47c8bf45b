"""Robots on patrol together: the load benchmark's check, flown short by three robots (its
counts of what each node sent against the recording, its cross-talk check, the verdicts),
and the two checks shown a drop and a message out of its namespace."""

from __future__ import annotations

import subprocess
import sys
from collections import Counter
from pathlib import Path

import pytest

from ronde import crosstalk, delivered, wire

from helpers import TESTS

BENCH = TESTS.parent / "bench" / "bench_load.py"


@pytest.mark.processes
@pytest.mark.timeout(300)
def test_three_robots_on_patrol_drop_nothing_and_keep_to_their_namespaces(
    tmp_path: Path,
) -> None:
    command = [sys.executable, BENCH, "--robots", "3", "--minutes", "4", "--out", tmp_path]
    done = subprocess.run(command, capture_output=True, text=True, timeout=280)
    assert done.returncode == 0, done.stdout + done.stderr
    lines = done.stdout.splitlines()
    assert [line.strip() for line in lines if line.endswith("as expected")] == [
        "r1: 2/2 as expected",
        "r2: 2/2 as expected",
        "r3: 2/2 as expected",
    ]
    acks = [line.split() for line in lines if "/sim/ack/perception" in line]
    assert len(acks) == 3 and all(int(row[2]) > 900 for row in acks), acks  # ~1000 answers
    assert "every verdict as expected, nothing dropped, no cross-talk" in lines


def _counts(sent: dict[str, int], unsent: dict[str, int], received: dict[str, int]) -> dict:
    return {"sent": Counter(sent), "unsent": Counter(unsent), "received": Counter(received)}


EVENTS, ACK, CLOCK = (
    "ronde/r1/supervisor/events",
    "ronde/r1/sim/ack/supervisor",
    "ronde/r1/sim/clock",
)


def test_a_message_the_sim_never_received_is_dropped() -> None:
    sim = _counts({}, {CLOCK: 50}, {EVENTS: 9, ACK: 50})
    supervisor = _counts({EVENTS: 10, ACK: 50}, {}, {})
    rows = delivered.compare(sim, {"r1-supervisor": supervisor}, Counter({CLOCK: 50, ACK: 50}))
    problems = {row.key: row.problem for row in rows}
    assert problems == {
        ACK: None,
        CLOCK: None,
        EVENTS: "r1-supervisor sent 10, the sim received 9",
    }


@pytest.mark.parametrize(("member", "late"), [("supervisor", 1), ("perception", 2)])
def test_late_answers_are_no_drop_but_one_more_is(member: str, late: int) -> None:
    """The answer to a member's last batch may take effect after the end, and so may
    perception's to the batch before it (its lag is two of its cycles): not recorded, and
    not a drop."""
    answers, node = f"ronde/r1/sim/ack/{member}", f"r1-{member}"
    sim = _counts({}, {}, {answers: 50})
    sent = _counts({answers: 50}, {}, {})
    (row,) = delivered.compare(sim, {node: sent}, Counter({answers: 50 - late}))
    assert (row.late, row.problem) == (late, None)
    (dropped,) = delivered.compare(sim, {node: sent}, Counter({answers: 49 - late}))
    assert dropped.problem == f"{node} sent 50, the recording holds {49 - late}"


def test_perceptions_last_two_batches_may_go_unanswered_in_the_recording() -> None:
    answers, batch = "ronde/r1/sim/ack/perception", "ronde/r1/sim/batch/perception"
    messages = [(batch, wire.encode(wire.Batch(tick=k, t=0.08 * k, dt=0.08))) for k in (0, 3, 6)]
    assert delivered.unanswered(messages) == {answers: [0]}


def test_a_batch_without_its_answer_in_the_recording_is_a_drop_but_the_last() -> None:
    batch, ack = "ronde/r1/sim/batch/supervisor", "ronde/r1/sim/ack/supervisor"
    messages = [(batch, wire.encode(wire.Batch(tick=k, t=0.08 * k, dt=0.08))) for k in (0, 2, 4)]
    messages.append((ack, wire.encode(wire.Ack(node="supervisor", tick=2))))
    assert delivered.unanswered(messages) == {ack: [0]}  # tick 4's answer may come after the end


def test_the_model_a_late_answer_carries_may_miss_the_recording_but_no_other() -> None:
    model, answers = "ronde/r1/perception/model", "ronde/r1/sim/ack/perception"
    sim = _counts({}, {}, {model: 10, answers: 30})
    perception = _counts({model: 10, answers: 30}, {}, {})
    for recorded_answers, problem in (
        (29, None),
        (30, "r1-perception sent 10, the recording holds 9"),
    ):
        rows = delivered.compare(
            sim, {"r1-perception": perception}, Counter({model: 9, answers: recorded_answers})
        )
        assert rows[0].problem == problem


def test_what_the_sim_made_and_the_recording_lost_is_dropped() -> None:
    sim = _counts({}, {CLOCK: 50}, {})
    (row,) = delivered.compare(sim, {}, Counter({CLOCK: 49}))
    assert row.problem == "the sim made 50, the recording holds 49"


def test_a_log_without_its_counts_names_itself(tmp_path: Path) -> None:
    log = tmp_path / "r1-perception.log"
    log.write_text("perception (r1): joined the sim's lockstep\n")
    with pytest.raises(ValueError, match=r"r1-perception\.log: no 'counted' line"):
        delivered.read_counts(log)


def _truth(t: float, x: float, y: float) -> bytes:
    return wire.encode(wire.Truth(t=t, x=x, y=y, theta=0.0))


STARTS = {"r1": ("dock", (28.5, 7.5)), "r2": ("corridor-1", (3.75, 7.5))}


def test_another_robots_truth_on_a_robots_key_is_cross_talk() -> None:
    messages = [
        ("ronde/r1/sim/truth", _truth(0.0, 28.5, 7.5)),
        ("ronde/r2/sim/truth", _truth(0.0, 3.75, 7.5)),
        ("ronde/r1/sim/truth", _truth(0.08, 28.49, 7.5)),
        ("ronde/r1/sim/truth", _truth(0.16, 3.75, 7.5)),  # r2's world on r1's key
        ("ronde/r3/sim/truth", _truth(0.0, 0.0, 0.0)),
    ]
    checked, problems = crosstalk.check(messages, STARTS)
    assert checked == 5
    assert problems == [
        "ronde/r1/sim/truth: t = 0.16 at (3.75, 7.50) after t = 0.08 at (28.49, 7.50): "
        "not the same robot's next tick",
        "ronde/r3/sim/truth: not under the namespace of a robot of the run",
    ]


def test_an_answer_from_another_node_is_cross_talk() -> None:
    ack = wire.encode(wire.Ack(node="perception", tick=3))
    checked, problems = crosstalk.check([("ronde/r1/sim/ack/supervisor", ack)], STARTS)
    assert checked == 1
    assert problems == ["ronde/r1/sim/ack/supervisor: an answer from 'perception'"]
