"""The `perception` node: the perception core on the bus, a lockstep member.

The sim reports its sonar ranges and beacon sightings every `report_every`-th tick (sim.node),
and this node acts on those ticks: it waits for the tick's sonar and beacon reports and the
vehicle's pose of that tick (they come on separate keys, in any order), sends the tick's
`CorrectPos` commands and takes the vehicle's answers (before acknowledging, so a correction
applies to the estimate it was computed from, whatever the machine's speed), publishes the
perception events, then acknowledges the tick; it corrects from the latest beacon
sightings, and interprets every sonar batch since its last turn. Anything malformed on a
key is dropped with a line on stderr.
"""

from __future__ import annotations

import math
import sys
from collections import deque
from typing import TypeVar

from ronde import wire
from ronde.node import Node
from ronde.perception.core import PerceptionCore
from ronde.vehicle.client import NoAnswer, VehicleClient

COMMAND_TIMEOUT = 0.5  # s for the vehicle to answer a CorrectPos
TIME_SLACK = 1e-9  # s
AHEAD = 1.0  # s: a report stamped further ahead of the sim's clock than this is refused

Batch = TypeVar("Batch", wire.BeaconBatch, wire.SonarBatch)


class PerceptionNode:
    """Runs a PerceptionCore on the bus."""

    def __init__(self, node: Node, core: PerceptionCore) -> None:
        self.node = node
        self.core = core
        self.clocks: deque[wire.Clock] = deque()
        self.beacons: list[wire.BeaconBatch] = []
        self.sonar: list[wire.SonarBatch] = []
        self.pose_t = self.sonar_t = self.beacons_t = self.clock_t = -math.inf
        self.every = core.robot.report_every
        self.vehicle = VehicleClient(node, timeout=COMMAND_TIMEOUT)
        keys = node.keys
        node.subscribe(keys.beacons, {keys.beacons: self._on_beacons})
        node.subscribe(keys.sonar, {keys.sonar: self._on_sonar})
        node.subscribe(keys.clock, {keys.clock: self._on_clock})
        node.subscribe(keys.pose, {keys.pose: self._on_pose})

    def _on_pose(self, payload: bytes) -> None:
        pose = wire.decode(payload, wire.Pose)
        self.core.on_pose(pose)
        self.pose_t = pose.t

    def _on_beacons(self, payload: bytes) -> None:
        batch = wire.decode(payload, wire.BeaconBatch)
        self.core.check_beacons(batch)
        self._check_time("BeaconBatch", batch.t)
        self.beacons.append(batch)
        self.beacons_t = max(self.beacons_t, batch.t)

    def _on_sonar(self, payload: bytes) -> None:
        batch = wire.decode(payload, wire.SonarBatch)
        self.core.check_sonar(batch)
        self._check_time("SonarBatch", batch.t)
        self.sonar.append(batch)
        self.sonar_t = max(self.sonar_t, batch.t)

    def _on_clock(self, payload: bytes) -> None:
        clock = wire.decode(payload, wire.Clock)
        if not math.isfinite(clock.t):
            raise wire.WireError("Clock.t: expected a finite number")
        self.clocks.append(clock)
        self.clock_t = max(self.clock_t, clock.t)

    def _check_time(self, what: str, t: float) -> None:
        """WireError for a report stamped too far ahead of the sim's clock to be the sim's
        (it would stand for reports still to come)."""
        if t > self.clock_t + AHEAD:
            raise wire.WireError(f"{what}.t: {t} is ahead of the sim's clock, at {self.clock_t}")

    def _warn(self, message: str) -> None:
        print(f"{self.node.name}: {message}", file=sys.stderr)

    def _ready(self, clock: wire.Clock) -> bool:
        """Whether all that the tick needs is in: the vehicle's pose of it and, on a report
        tick, the sim's sonar and beacon reports of it."""
        t = clock.t - TIME_SLACK
        if clock.tick == 0 or clock.tick % self.every:
            return True
        return self.pose_t >= t and self.sonar_t >= t and self.beacons_t >= t

    def _next_tick(self) -> wire.Clock | None:
        """The next clock tick once all it needs is in; None on a stop."""
        while not self.node.stopping.is_set():
            if self.clocks and self._ready(self.clocks[0]):
                return self.clocks.popleft()
            self.node.run_once(0.05)
        return None

    def _due(self, batches: list[Batch], t: float) -> list[Batch]:
        """Take the batches of instants up to t off `batches`; later ones (a sim paced on the
        wall clock does not wait) stay for the next turn."""
        due = [b for b in batches if b.t <= t + TIME_SLACK]
        batches[:] = [b for b in batches if b.t > t + TIME_SLACK]
        return due

    def _correct(self, text: str) -> None:
        """Send one CorrectPos and give the vehicle's answer to the core."""
        answer = self.vehicle.send(text)
        if isinstance(answer, NoAnswer):
            self._warn(f"{answer.error}: correction not applied")
            return
        if not answer.ok:
            self._warn(f"the vehicle refused a correction: {answer.error}")
        try:
            self.core.on_correction(answer)
        except ValueError as exc:
            self._warn(f"bad answer to a correction: {exc}")

    def _process(self, clock: wire.Clock) -> None:
        for batch in self._due(self.beacons, clock.t)[-1:]:  # the sightings from this pose
            for text in self.core.on_beacons(batch):
                self._correct(text)
        for batch in self._due(self.sonar, clock.t):
            for event in self.core.on_sonar(batch):
                self.node.put(self.node.keys.perception_events, event)

    def run(self) -> None:
        """Join the lockstep and perceive every tick until SIGTERM or SIGINT."""
        if not self.node.join_lockstep(every=self.every):
            return
        try:
            while (clock := self._next_tick()) is not None:
                if clock.tick % self.every:
                    continue
                if clock.tick > 0:  # tick 0: the sim gathering its members
                    self._process(clock)
                self.node.ack(clock.tick)
        finally:
            self.node.leave_lockstep()
