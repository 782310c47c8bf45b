"""The `perception` node: the Perceiver (ronde.perception.perceiver) on the bus, a lockstep
member.

It acts on the ticks the sonar ring and the beacon sensor report on (every
`report_every`-th tick, the 240 ms perception cycle), and its corrections take effect LAG
cycles later (docs/design.md §1.2): those of tick k before the vehicle's cycle of tick k +
6, applied to its estimate of tick k and run forward again. So the sim runs on to the next
batch while perception works on one, and perception works on that one while the sim runs
on, two batches outstanding; the window keeps the corrections not yet applied
(ronde.perception.window), and its events reach the supervisor from tick k + 6. Each batch
brings the vehicle's estimate of every tick since the last one, every sonar range fired
since and the beacon sensor's reading of the tick; perception first takes the vehicle's
answers to the corrections that took effect since, then the estimates, corrects from the
beacon sightings and interprets the sonar ranges. Its acknowledgement carries the tick's
`CorrectPos` commands, its perception events (which the sim forwards to the supervisor:
intruders, "route-blocked", "door-closed", "kidnap", "relocalized", "lost"), a `ResetPos`
instead of its corrections when it relocalizes after a kidnap, and, once every turn of the
sonar ring, the composite model (which the sim records at the cycle it takes effect); the
events go out on `perception/events` and the model on `perception/model` as well, for
whoever watches. A batch that is malformed, or one the robot's sensors could not have sent,
is dropped with a line on stderr.

The interface procedures are queryables answered from the zenoh thread: `perception/free`
(wire.FreeDistanceQuery -> wire.FreeDistance) and `perception/near` (wire.NearQuery ->
wire.NearSegments). Each answers from the model as it was after a perception cycle: the
latest one, or, for a query naming `at` (a sim time), the latest at or before it, waited
for while perception has not yet reached it. An asker in lockstep that names the time of
its own tick therefore gets the same answer however fast the processes ran. A query that is
not one, or that no robot could mean, gets `wire.Reply(ok=False, error=...)` naming the
field; nothing changes.
"""

from __future__ import annotations

import functools
import sys
import threading
from collections import deque
from collections.abc import Callable
from dataclasses import dataclass
from typing import TypeVar

from ronde import wire
from ronde.bus import BusOptions
from ronde.node import Node
from ronde.perception import queries
from ronde.perception.core import check_pose
from ronde.perception.perceiver import Perceiver, Settings
from ronde.perception.queries import ModelView
from ronde.places.model import PlaceNetwork
from ronde.vehicle import protocol

WANTS = ("poses", "sonar", "beacons")
LAG = 2  # perception cycles from a batch to its corrections taking effect: one to work on
# it while the sim runs the next, one for the sim to run while it works on that next
VIEWS = 64  # perception cycles kept for the queries naming a time (15 s of 240 ms)
WAIT = 5.0  # wall s a query naming a time waits for perception to reach it
TIME_SLACK = 1e-6  # s

Q = TypeVar("Q", bound=wire.Message)


@dataclass(frozen=True)
class Snapshot:
    """The model after one perception cycle: as the queries read it, and as the wire
    carries it (the message made when first asked for: a ring turn's cycles go on the wire
    once, and a near query needs one now and then)."""

    tick: int
    view: ModelView

    @functools.cached_property
    def message(self) -> wire.PerceptionModel:
        return self.view.message()


class PerceptionNode:
    """Runs a Perceiver on the bus."""

    def __init__(self, node: Node, core: Perceiver) -> None:
        self.node = node
        self.core = core
        self.every = core.robot.report_every
        self._snapshots: deque[Snapshot] = deque(maxlen=VIEWS)
        self._dt: float | None = None
        self._done = threading.Condition()

    def _check(self, batch: wire.Batch) -> None:
        """WireError for a batch the robot's sensors and vehicle could not have sent."""
        for pose in batch.poses:
            check_pose(pose)
        self.core.check_sonar(wire.SonarBatch(t=batch.t, ranges=batch.sonar))
        if batch.beacons is not None:
            self.core.check_beacons(batch.beacons)

    def _warn(self, message: str) -> None:
        print(f"{self.node.name}: {message}", file=sys.stderr)

    def _process(
        self, batch: wire.Batch
    ) -> tuple[list[str], list[wire.PerceptionEvent], wire.PerceptionModel | None]:
        """The batch's corrections, events and, at the end of a ring turn, the model."""
        for reply in batch.replies:
            if not reply.ok:
                self._warn(f"the vehicle refused a correction: {reply.error}")
            self.core.on_correction(reply)
        for pose in batch.poses:  # the batch checked as it came (`_check`)
            self.core.on_pose(pose, checked=True)
        beacons = batch.beacons
        tested = self.core.on_beacons(beacons, checked=True) if beacons is not None else []
        sonar = wire.SonarBatch(t=batch.t, ranges=batch.sonar)
        percepts = self.core.on_sonar(sonar, checked=True)
        commands = [
            protocol.correct_pos(c.pose.Y.tolist(), c.pose.K.tolist())
            for c in [*tested, *percepts.corrections]
            if c.accepted and c.pose is not None
        ]
        if percepts.reset is not None:  # corrections of the pose it leaves are void
            commands = [protocol.reset_pos(percepts.reset.pose, percepts.reset.covariance.tolist())]
        snapshot = Snapshot(batch.tick, self.core.view())
        with self._done:
            self._dt = batch.dt
            self._snapshots.append(snapshot)
            self._done.notify_all()
        for event in percepts.events:
            self.node.put(self.node.keys.perception_events, event)
        if not percepts.cycle:
            return commands, percepts.events, None
        self.node.offer(self.node.keys.model, snapshot.message)
        return commands, percepts.events, snapshot.message

    def _snapshot(self, at: float | None) -> Snapshot | None:
        """The model after the latest cycle (at or before sim time `at`), waiting up to WAIT
        for perception to reach `at`; None before its first."""
        with self._done:
            if at is None:
                return self._snapshots[-1] if self._snapshots else None
            self._done.wait_for(lambda: self._reached(at), timeout=WAIT)
            kept = [s for s in self._snapshots if s.view.t <= at + TIME_SLACK]
            return kept[-1] if kept else None

    def _reached(self, at: float) -> bool:
        """Whether perception has done every cycle at or before sim time `at`: its next is
        later (its cycles come every `every` ticks)."""
        if self.node.stopping.is_set():
            return True
        if not self._snapshots or self._dt is None:
            return False
        last = self._snapshots[-1]
        return (last.tick + self.every) * self._dt > at + TIME_SLACK

    def _answer(self, payload: bytes, kind: type[Q], answer: Callable[[Q], wire.Message]) -> bytes:
        try:
            query = wire.decode(payload, kind)
            return wire.encode(answer(query))
        except ValueError as exc:  # wire.WireError among them
            return wire.encode(wire.Reply(ok=False, error=str(exc)))

    def _free(self, query: wire.FreeDistanceQuery) -> wire.Message:
        q = queries.checked_free(query)
        snapshot = self._snapshot(q.at)
        if snapshot is None:
            return wire.FreeDistance(t=0.0, distance=q.reach)
        segments = snapshot.view.segments
        if q.obstacles_only:
            segments = tuple(s for s in segments if s.explained is None)
        found = queries.free_distance(segments, (q.x, q.y, q.theta), q.width, q.reach)
        return wire.FreeDistance(
            t=snapshot.view.t,
            distance=found.distance,
            blocked_by=found.blocked_by,
            explained=found.explained,
        )

    def _near(self, query: wire.NearQuery) -> wire.Message:
        q = queries.checked_near(query)
        snapshot = self._snapshot(q.at)
        if snapshot is None:
            return wire.NearSegments(t=0.0, segments=[])
        found = queries.segments_near(snapshot.view.segments, (q.x, q.y), q.radius)
        by_id = {s.id: s for s in snapshot.message.segments}
        return wire.NearSegments(t=snapshot.view.t, segments=[by_id[s.id] for s in found])

    def run(self) -> None:
        """Join the lockstep and perceive every batch until SIGTERM or SIGINT."""
        keys = self.node.keys
        self.node.queryable(
            keys.free, lambda p: self._answer(p, wire.FreeDistanceQuery, self._free)
        )
        self.node.queryable(keys.near, lambda p: self._answer(p, wire.NearQuery, self._near))
        every = self.every
        if not self.node.join_lockstep(every, LAG * every, WANTS, check=self._check):
            return
        try:
            while (batch := self.node.next_batch()) is not None:
                if batch.tick > 0:
                    commands, events, model = self._process(batch)
                else:
                    commands, events, model = [], [], None
                self.node.ack(batch.tick, commands=commands, percepts=events, model=model)
        finally:
            with self._done:
                self._done.notify_all()
            self.node.leave_lockstep()


def serve(
    network: PlaceNetwork,
    robot: str,
    options: BusOptions,
    settings: Settings | None = None,
    leave_with_clock: bool = True,
) -> None:
    """The perception node's life: its session open, it perceives until it stops (or the
    sim's clock ends, `leave_with_clock`)."""
    with Node("perception", robot, options, leave_with_clock) as node:
        PerceptionNode(node, Perceiver(network, settings=settings or Settings())).run()
