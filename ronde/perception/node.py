"""The `perception` node: the perception core on the bus, a lockstep member.

It acts on the ticks the sonar ring and the beacon sensor report on (every
`report_every`-th tick, the 240 ms perception cycle) and its corrections take effect
`report_every` ticks later, so the sim runs on while it works. Each batch brings the
vehicle's estimate of every tick since the last one, every sonar range fired since and the
beacon sensor's reading of the tick; perception first takes the vehicle's answers to its
last corrections, then the estimates, corrects from the beacon sightings and interprets the
sonar ranges. Its acknowledgement carries the tick's `CorrectPos` commands and perception
events (which the sim forwards to the supervisor); the events also go out on
`perception/events` for whoever watches. A batch that is malformed, or one the robot's
sensors could not have sent, is dropped with a line on stderr.
"""

from __future__ import annotations

import sys

from ronde import wire
from ronde.bus import BusOptions
from ronde.node import Node
from ronde.perception.core import PerceptionCore, check_pose
from ronde.places.model import PlaceNetwork

WANTS = ("poses", "sonar", "beacons")


class PerceptionNode:
    """Runs a PerceptionCore on the bus."""

    def __init__(self, node: Node, core: PerceptionCore) -> None:
        self.node = node
        self.core = core
        self.every = core.robot.report_every

    def _check(self, batch: wire.Batch) -> None:
        """WireError for a batch the robot's sensors and vehicle could not have sent."""
        for pose in batch.poses:
            check_pose(pose)
        self.core.check_sonar(wire.SonarBatch(t=batch.t, ranges=batch.sonar))
        if batch.beacons is not None:
            self.core.check_beacons(batch.beacons)

    def _warn(self, message: str) -> None:
        print(f"{self.node.name}: {message}", file=sys.stderr)

    def _process(self, batch: wire.Batch) -> tuple[list[str], list[wire.PerceptionEvent]]:
        """The batch's corrections and events."""
        for reply in batch.replies:
            if not reply.ok:
                self._warn(f"the vehicle refused a correction: {reply.error}")
            try:
                self.core.on_correction(reply)
            except ValueError as exc:
                self._warn(f"bad answer to a correction: {exc}")
        for pose in batch.poses:
            self.core.on_pose(pose)
        commands = self.core.on_beacons(batch.beacons) if batch.beacons is not None else []
        events = self.core.on_sonar(wire.SonarBatch(t=batch.t, ranges=batch.sonar))
        for event in events:
            self.node.put(self.node.keys.perception_events, event)
        return commands, events

    def run(self) -> None:
        """Join the lockstep and perceive every batch until SIGTERM or SIGINT."""
        every = self.every
        if not self.node.join_lockstep(every, every, WANTS, check=self._check):
            return
        try:
            while (batch := self.node.next_batch()) is not None:
                commands, events = self._process(batch) if batch.tick > 0 else ([], [])
                self.node.ack(batch.tick, commands=commands, percepts=events)
        finally:
            self.node.leave_lockstep()


def serve(
    network: PlaceNetwork, robot: str, options: BusOptions, leave_with_clock: bool = True
) -> None:
    """The perception node's life: its session open, it perceives until it stops (or the
    sim's clock ends, `leave_with_clock`)."""
    with Node("perception", robot, options, leave_with_clock) as node:
        PerceptionNode(node, PerceptionCore(network)).run()
