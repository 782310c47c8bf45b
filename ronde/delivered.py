"""Whether a run's messages all arrived: what each node says it sent and received on each
key (its `counted` line, ronde.node) against what the run's recording holds.

A run's recording is written by the sim, in its own process (ronde.sim.node): what the sim
makes it records as it makes it, whether or not anyone listens (a key nobody subscribes to
is offered, counted `unsent`, and recorded all the same); a member's acknowledgement, and
the events, alarms, plan and model it carries, at the cycle it takes effect; whatever
else it hears on a robot's keys, as it hears it. So, per key:

- a key the sim makes: the recording holds every one made (the recorder lost none), and
  every process that subscribes to it (a member, its batches) received every one sent;
- a member's key: the sim received every one the member sent, and the recording holds
  every one. The answer to the batch of the sim's last tick is sent after the sim's clock
  has ended: the sim may close before it arrives, and its commands would take effect after
  the end, so it is not recorded; nor is any other whose commands take effect after the
  end (perception's lag is two of its cycles, so the answer to its batch before the last
  is not recorded either). Such answers (`late`: one per member, two for perception) are
  not a loss, nor the model or plan they carry (one each at most): the sim received them,
  the recording does not hold them. The events they may carry are not allowed for: a
  recording short of events is told.
  Which one is missing the counts cannot say; the recording can: every batch it holds
  for a member but the last (the last two, perception's) is answered by an
  acknowledgement of the same tick it holds (`unanswered`).

Queries (vehicle commands, lockstep requests, mission status) are not published samples:
nobody counts them here.
"""

from __future__ import annotations

import json
import re
from collections import Counter
from collections.abc import Iterable
from dataclasses import dataclass
from pathlib import Path

from ronde import wire

COUNTED = re.compile(r"^(?P<node>[\w-]+) \((?P<robot>[\w-]+)\): counted (?P<counts>\{.*\})$")
KINDS = ("sent", "unsent", "received")
LATE = 1  # answers per member whose commands may take effect after the sim's last tick
LATE_BY_MEMBER = {"perception": 2}  # its lag two of its cycles (ronde.perception.node.LAG)
ONE_AN_ANSWER = ("perception/model", "supervisor/plan")  # carried at most once an answer


@dataclass(frozen=True)
class Row:
    """One key: who made it, how many, how many the others received and the recording holds."""

    key: str
    made_by: str
    made: int  # sent, and for the sim also offered unheard
    received: int | None  # by the processes that subscribe to it; None: none does
    recorded: int
    late: int  # made after the sim's end, allowed to miss the recording
    problem: str | None  # what does not add up; None: nothing was dropped


Counts = dict[str, Counter[str]]


def read_counts(log: Path) -> Counts:
    """What a node's log says it counted (its last `counted` line). ValueError naming the
    log when it has none (the node did not close its session: it was killed)."""
    for line in reversed(log.read_text().splitlines()):
        found = COUNTED.match(line)
        if found:
            said = json.loads(found["counts"])
            return {kind: Counter(said.get(kind, {})) for kind in KINDS}
    raise ValueError(f"{log}: no 'counted' line (the node did not close its session)")


def compare(sim: Counts, members: dict[str, Counts], recorded: Counter[str]) -> list[Row]:
    """One row for every key the sim, a member or the recording names."""
    keys = set(recorded)
    for counts in [sim, *members.values()]:
        keys |= set(counts["sent"]) | set(counts["unsent"]) | set(counts["received"])
    late = {  # member -> its answers the recording lacks
        name: sum(n - recorded[key] for key, n in c["sent"].items() if "/sim/ack/" in key)
        for name, c in members.items()
    }
    return [_row(key, sim, members, recorded[key], late) for key in sorted(keys)]


def _row(
    key: str, sim: Counts, members: dict[str, Counts], recorded: int, late: dict[str, int]
) -> Row:
    listeners = [c["received"][key] for c in members.values() if key in c["received"]]
    received = sum(listeners) if listeners else None
    if key in sim["sent"] or key in sim["unsent"]:
        made = sim["sent"][key] + sim["unsent"][key]
        problem = None
        if recorded != made:
            problem = f"the sim made {made}, the recording holds {recorded}"
        elif received is not None and received != sim["sent"][key] * len(listeners):
            problem = f"the sim sent {sim['sent'][key]}, its subscribers received {received}"
        return Row(key, "sim", made, received, recorded, 0, problem)
    makers = [name for name, c in members.items() if key in c["sent"]]
    if not makers:
        return Row(key, "nobody", 0, sim["received"][key], recorded, 0, "no node says it sent it")
    made = sum(members[name]["sent"][key] for name in makers)
    heard = sim["received"][key]
    answers = _late(key) if "/sim/ack/" in key else 0
    allowed = answers
    if key.split("/", 2)[2] in ONE_AN_ANSWER:
        allowed = min(_late(key), *(late[name] for name in makers))
    problem = None
    if not made - answers <= heard <= made:
        problem = f"{', '.join(makers)} sent {made}, the sim received {heard}"
    elif not made - allowed <= recorded <= heard:
        problem = f"{', '.join(makers)} sent {made}, the recording holds {recorded}"
    return Row(key, ", ".join(makers), made, heard, recorded, made - recorded, problem)


def _late(key: str) -> int:
    """The answers of the member of a key (its acknowledgements', or of what they carry:
    `ronde/<robot>/<member>/...`) whose commands may take effect after the sim's last
    tick."""
    parts = key.split("/")
    member = parts[-1] if "/sim/ack/" in key else parts[2]
    return LATE_BY_MEMBER.get(member, LATE)


def run_counts(out: Path) -> tuple[Counts, dict[str, Counts]]:
    """The sim's counts (`sim.log`) and each member's (by log name, `r1-perception`) from a
    run's logs folder `out`/logs; the logs of processes that are no node (`picture.log`)
    are left out."""
    folder = out / "logs"
    if not (folder / "sim.log").is_file():
        raise ValueError(f"{folder}: no sim.log")
    members = {log.stem: read_counts(log) for log in sorted(folder.glob("*-*.log"))}
    return read_counts(folder / "sim.log"), members


def unanswered(messages: Iterable[tuple[str, bytes]]) -> dict[str, list[int]]:
    """For each member's acknowledgement key, the ticks of the batches the recording holds
    for it that no acknowledgement it holds answers, the last batch (perception's last
    two) left out (its answer may take effect after the end); and acknowledgements of no
    batch held."""
    batches: dict[str, list[int]] = {}
    acks: dict[str, set[int]] = {}
    for key, payload in messages:
        if "/sim/batch/" in key:
            batches.setdefault(key.replace("/sim/batch/", "/sim/ack/"), []).append(
                wire.decode(payload, wire.Batch).tick
            )
        elif "/sim/ack/" in key:
            acks.setdefault(key, set()).add(wire.decode(payload, wire.Ack).tick)
    missing = {}
    for key in sorted(batches.keys() | acks.keys()):
        sent, answered = batches.get(key, []), acks.get(key, set())
        ticks = sorted(set(sent[: len(sent) - _late(key)]) - answered)
        ticks += sorted(answered - set(sent))
        if ticks:
            missing[key] = ticks
    return missing
