"""The vehicle controller as the simulator hosts it (docs/design.md §1.1): one VehicleCore, stepped
once per tick with that tick's encoders, its commands taken at tick boundaries.

A lockstep member's commands computed on tick k take effect at a later boundary, before
the vehicle's cycle of tick k + lag, in a fixed order (the tick they were computed on,
then the member's name, then their order in its acknowledgement), so when they arrived does
not matter. A pose command (CorrectPos, ResetPos) speaks of the estimate of tick k: it is
applied to the state the vehicle held after its cycle of tick k, and the odometric
increments (dS, dtheta) of the cycles since are run again from there (§4.4-4.5), with the
pose commands those cycles took, so a correction computed against the estimate of tick k
is exact however late it takes effect. Pose commands that follow one another at a
boundary for the same estimate (an acknowledgement's corrections) are applied together and
the cycles since run again once, with the result of running them again after each. An
outside client's command is applied at once, between two cycles, and answered from the
state it met.

Pure and deterministic: no clock, no I/O; the node serialises the calls.
"""

from __future__ import annotations

import itertools
from collections.abc import Sequence
from dataclasses import dataclass, field

import msgspec

from ronde import wire
from ronde.vehicle import protocol
from ronde.vehicle.core import VehicleCore
from ronde.vehicle.odometry import State

HISTORY = 64  # cycles kept for pose commands that come late (5 s of 80 ms ticks)
POSE_COMMANDS = (protocol.CorrectPos, protocol.ResetPos)


@dataclass(order=True)
class Scheduled:
    """A member's command waiting for its boundary; ordered as boundaries apply them."""

    effect: int  # the tick whose cycle it precedes
    stamp: int  # the tick it was computed on
    member: str
    seq: int  # its place among the member's commands of that tick
    command: protocol.Command | None = field(compare=False)
    error: str | None = field(compare=False, default=None)  # why it could not be read


class HostedVehicle:
    """A VehicleCore with its commands scheduled by tick and its recent history kept."""

    def __init__(self, core: VehicleCore, history: int = HISTORY) -> None:
        self.core = core
        self.history = history
        self.tick = -1  # the last tick the vehicle has cycled on
        self._scheduled: list[Scheduled] = []
        self._after: dict[int, State] = {}  # the odometry after each cycle
        self._increments: dict[int, tuple[float, float] | None] = {}  # (dS, dtheta) of each
        self._log: dict[int, list[protocol.Command]] = {}  # pose commands taken before each cycle
        self._poses: dict[int, wire.Pose] = {}  # the estimate of each cycle, as held now
        self._replies: dict[str, list[wire.Reply]] = {}

    def schedule(self, member: str, stamp: int, lag: int, texts: Sequence[str]) -> None:
        """A member's commands computed on tick `stamp` (its acknowledgement's, in order):
        they take effect before the cycle of tick stamp + lag (or the next cycle, if that
        one is past); their replies wait in `take_replies`."""
        effect = max(stamp + lag, self.tick + 1)
        for seq, text in enumerate(texts):
            try:
                command: protocol.Command | None = protocol.parse(text)
                error = None
            except ValueError as exc:
                command, error = None, str(exc)
            self._scheduled.append(Scheduled(effect, stamp, member, seq, command, error))

    def take_events(self) -> list[wire.VehicleEvent]:
        """The controller's events since the last call."""
        events, self.core.events = self.core.events, []
        return events

    def take_replies(self, member: str) -> list[wire.Reply]:
        """The answers to the member's commands taken so far, in order, once."""
        return self._replies.pop(member, [])

    def command(self, text: str | bytes) -> wire.Reply:
        """An outside client's command, applied now; a pose command counts as given for the
        estimate of the last cycle."""
        try:
            command = protocol.parse(text)
        except ValueError as exc:
            return wire.Reply(ok=False, error=str(exc))
        return self._take(command, self.tick)

    def step(self, tick: int, encoders: wire.Encoders) -> tuple[wire.Motors, wire.Pose]:
        """Take the commands due before this tick's cycle, then run the cycle (§4.3-4.8)."""
        due = sorted(s for s in self._scheduled if s.effect <= tick)
        if due:
            self._scheduled = [s for s in self._scheduled if s.effect > tick]
        for stamp, group in itertools.groupby(due, key=self._estimate):
            items = list(group)
            if stamp is None:
                replies = [self._answer(item) for item in items]
            else:  # pose commands given for one estimate: the cycles since run again once
                replies = self._correct([item.command for item in items], stamp)
            for item, reply in zip(items, replies, strict=True):
                self._replies.setdefault(item.member, []).append(reply)
        motors, pose = self.core.step(encoders)
        self.tick = tick
        self._after[tick] = self.core.odometry.state
        self._increments[tick] = self.core.increment
        self._poses[tick] = pose
        old = tick - self.history
        for kept in (self._after, self._increments, self._poses, self._log):
            kept.pop(old, None)
        return motors, pose

    def pose(self, tick: int) -> wire.Pose | None:
        """The estimate of a recent tick as the vehicle holds it now: the pose commands
        taken since for that tick or an earlier one included. None when not kept."""
        return self._poses.get(tick)

    def _estimate(self, item: Scheduled) -> int | None:
        """The tick whose estimate a scheduled pose command goes back to; None for any
        other command (and for one before the first cycle)."""
        return self._back_to(item.stamp) if isinstance(item.command, POSE_COMMANDS) else None

    def _back_to(self, stamp: int) -> int | None:
        if stamp > self.tick or stamp not in self._after:
            stamp = self.tick  # too old to go back to: it stands for the estimate of now
        return stamp if stamp in self._after else None

    def _answer(self, item: Scheduled) -> wire.Reply:
        if item.command is None:
            return wire.Reply(ok=False, error=item.error)
        return self._take(item.command, item.stamp)

    def _take(self, command: protocol.Command, stamp: int) -> wire.Reply:
        """Apply one command now: a pose command to the estimate of tick `stamp`, then run
        forward again; any other to the controller as it is."""
        back = self._back_to(stamp) if isinstance(command, POSE_COMMANDS) else None
        if back is None:
            return self.core.apply(command)
        return self._correct([command], back)[0]

    def _correct(self, commands: list[protocol.Command], stamp: int) -> list[wire.Reply]:
        """Apply pose commands, in order, to the estimate of tick `stamp` (one that is
        kept), after those taken for it before, then run the cycles since forward again;
        a refused one leaves the estimate as the others made it."""
        odometry = self.core.odometry
        now = odometry.state
        odometry.restore(self._after[stamp])
        taken = self._log.setdefault(stamp + 1, [])
        for earlier in taken:
            self.core.apply(earlier)
        replies = [self.core.apply(command) for command in commands]
        applied = [command for command, reply in zip(commands, replies, strict=True) if reply.ok]
        if not applied:
            odometry.restore(now)
            return replies
        taken += applied
        for cycle in range(stamp + 1, self.tick + 1):
            increment = self._increments[cycle]
            if increment is not None:
                odometry.predict(*increment)  # §4.4-4.5, again
            self._after[cycle] = state = odometry.state
            x, y, theta, cov = state
            self._poses[cycle] = msgspec.structs.replace(
                self._poses[cycle], x=x, y=y, theta=theta, cov=[list(row) for row in cov]
            )
            for later in self._log.get(cycle + 1, []):
                self.core.apply(later)  # a refusal now leaves the state as it is
        return replies
