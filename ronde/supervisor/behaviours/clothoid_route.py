"""Following a polyline without stopping at its corners (§4.9).

The route is cut into runs at corners too sharp to smooth; each run is driven in one
move. The robot turns on the spot toward the run's first leg, then sends `m` with the
length of the whole run still ahead, re-sent every `refresh` seconds, and steers along
each leg's line (§4.2). Where the straight part of a leg ends it sends one `t` through the
corner whose angular acceleration and speed, k v_s^2 and c_peak v_s, make the turn that
corner's clothoid pair at the current forward speed (§4.9). A GoTo drives the last leg of
each run, so the run ends stopped at its last point.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from enum import StrEnum
from itertools import pairwise

from ronde.angles import wrap
from ronde.motion import MotionOptions
from ronde.supervisor.behaviours.behaviour import Behaviour, Observation, Status, at
from ronde.supervisor.behaviours.go_to import (
    ALIGN,
    PROGRESS,
    Beat,
    GoTo,
    hemmed,
    translate_and_steer,
)
from ronde.supervisor.behaviours.motion import Watch
from ronde.supervisor.behaviours.turn_to import TurnTo
from ronde.supervisor.clothoid import ClothoidTurn, clothoid_turn, sharpness_for
from ronde.vehicle import protocol

Point = tuple[float, float]

SMOOTH_LIMIT = math.radians(150.0)  # a sharper corner ends a run: stop, turn on the spot
MIN_DEFLECTION = math.radians(1.0)  # a straighter corner is dropped from the route
LOOKAHEAD = 1.0  # m: steering along a leg aims this far ahead on its line
MIN_TURNING_SPEED = 0.05  # m/s: the forward speed a corner's turn is sized for, at least
MAX_LEAD = 0.25  # s: a turn is sent this far ahead at most, one cycle's travel normally


@dataclass(frozen=True)
class Leg:
    start: Point
    end: Point

    @property
    def length(self) -> float:
        return math.hypot(self.end[0] - self.start[0], self.end[1] - self.start[1])

    @property
    def direction(self) -> float:
        return math.atan2(self.end[1] - self.start[1], self.end[0] - self.start[0])

    def along(self, x: float, y: float) -> tuple[float, float]:
        """(distance along the leg from its start, signed distance left of its line)."""
        c, s = math.cos(self.direction), math.sin(self.direction)
        dx, dy = x - self.start[0], y - self.start[1]
        return dx * c + dy * s, dy * c - dx * s


@dataclass(frozen=True)
class Run:
    """Legs driven without stopping; turns[i] joins legs[i] to legs[i + 1]."""

    legs: tuple[Leg, ...]
    turns: tuple[ClothoidTurn, ...]

    def straight_end(self, i: int) -> float:
        """How far along leg i its straight part ends, where the next turn begins."""
        tangent = self.turns[i].tangent_length if i < len(self.turns) else 0.0
        return self.legs[i].length - tangent

    def remaining(self, i: int, along: float) -> float:
        """Path length from `along` on leg i to the run's end, over the turns."""
        ahead = max(self.straight_end(i) - along, 0.0)
        for j in range(i + 1, len(self.legs)):
            start = self.turns[j - 1].tangent_length
            ahead += self.turns[j - 1].length + self.straight_end(j) - start
        return ahead


def plan_runs(
    start: Point, points: list[Point], sharpness: float, max_curvature: float, tolerance: float
) -> list[Run]:
    """The runs from `start` through `points`: points within `tolerance` of the start or
    repeating the one before are dropped, as are nearly straight corners; a corner sharper
    than SMOOTH_LIMIT ends a run. Each turn is drawn smaller where it would take more than
    half of a leg it joins."""
    path = [start]
    for point in points:
        if math.dist(point, path[-1]) > (tolerance if len(path) == 1 else 1e-9):
            path.append(point)
    j = 1
    while j < len(path) - 1:
        if abs(_deflection(path[j - 1], path[j], path[j + 1])) < MIN_DEFLECTION:
            del path[j]
        else:
            j += 1
    runs: list[list[Point]] = [path[:1]]
    for j in range(1, len(path)):
        runs[-1].append(path[j])
        if j < len(path) - 1 and abs(_deflection(*path[j - 1 : j + 2])) > SMOOTH_LIMIT:
            runs.append([path[j]])
    return [_run(run, sharpness, max_curvature) for run in runs if len(run) > 1]


def _deflection(a: Point, b: Point, c: Point) -> float:
    into = math.atan2(b[1] - a[1], b[0] - a[0])
    out = math.atan2(c[1] - b[1], c[0] - b[0])
    return wrap(out - into)


def _run(points: list[Point], sharpness: float, max_curvature: float) -> Run:
    legs = tuple(Leg(a, b) for a, b in pairwise(points))
    turns = []
    for into, out in pairwise(legs):
        corner = clothoid_turn(wrap(out.direction - into.direction), sharpness, max_curvature)
        room = min(into.length, out.length) / 2
        if corner.tangent_length > room:
            corner = corner.scaled(room / corner.tangent_length)
        turns.append(corner)
    return Run(legs, tuple(turns))


class Phase(StrEnum):
    aim = "aim"  # turn on the spot toward the run's first leg
    leg = "leg"  # move along a leg, refreshing and steering
    corner = "corner"  # the clothoid turn at the end of a leg
    last = "last"  # the GoTo along the run's last leg


class ClothoidRoute(Behaviour):
    """The clothoid procedure of FollowRoute; see the module docstring."""

    name = "follow-route"

    def __init__(
        self,
        points: list[Point],
        motion: MotionOptions,
        heading: float | None,
    ) -> None:
        self.points = points
        self.motion = motion
        self._last_leg = GoTo(*points[-1], motion, heading)
        super().__init__(f"following a route of {len(points)} points")
        self._runs: list[Run] = []
        self._run = 0
        self._leg = 0
        self._phase = Phase.aim
        self._turning: TurnTo | None = None
        self._going: GoTo | None = None
        self._watch: Watch | None = None
        self._beat = Beat(motion.refresh)
        self._since = 0.0  # when it last made progress
        self._best = math.inf  # the least path length still ahead in the current leg
        self._last_t: float | None = None

    def start(self, obs: Observation) -> list[str]:
        """The runs from where the robot starts; with none (every point within tolerance of
        it), only the GoTo to the route's end is left."""
        start, tolerance = (obs.x, obs.y), self.motion.tolerance
        self._runs = plan_runs(start, self.points, self._sharpness(), self._curvature(), tolerance)
        self._since = obs.t
        if not self._runs:
            self._phase = Phase.last
        return []

    def update(self, obs: Observation) -> list[str]:
        dt = 0.0 if self._last_t is None else min(obs.t - self._last_t, MAX_LEAD)
        self._last_t = obs.t
        if self._phase is Phase.last:
            return self._finish(obs)
        if obs.t - self._since > self.motion.timeout:
            return self.stop(f"no progress on leg {self._leg + 1} for {self.motion.timeout:g} s")
        run = self._runs[self._run]
        if self._phase is Phase.aim:
            return self._aim(obs, run)
        if self._phase is Phase.leg:
            return self._drive(obs, run, dt)
        return self._corner(obs, run)

    def _sharpness(self) -> float:
        """The sharpness the turn acceleration draws at the route's speed (§4.9)."""
        return sharpness_for(math.radians(self.motion.turn_accel), self.motion.speed)

    def _curvature(self) -> float:
        """The curvature cap: `max_curvature`, and no faster a turn than `turn_speed`."""
        return min(
            self.motion.max_curvature, math.radians(self.motion.turn_speed) / self.motion.speed
        )

    def _aim(self, obs: Observation, run: Run) -> list[str]:
        if self._turning is None:
            direction = run.legs[0].direction
            if abs(wrap(direction - obs.theta)) <= ALIGN:
                return self._enter_leg(obs, run, 0)
            self._turning = TurnTo(direction, self.motion)
        commands = self._turning.step(obs)
        self.reason = self._turning.reason
        if self._turning.status is not Status.done:
            return commands
        self._turning = None
        return self._enter_leg(obs, run, 0)

    def _enter_leg(self, obs: Observation, run: Run, i: int) -> list[str]:
        self._leg = i
        self._since, self._best = obs.t, math.inf
        if i == len(run.legs) - 1:
            return self._enter_last(obs, run)
        self._phase = Phase.leg
        self.reason = f"leg {i + 1} toward {at(*run.legs[i].end)}"
        return self._refresh(obs, run)

    def _drive(self, obs: Observation, run: Run, dt: float) -> list[str]:
        leg = run.legs[self._leg]
        along, _ = leg.along(obs.x, obs.y)
        remaining = run.remaining(self._leg, along)
        if remaining < self._best - PROGRESS:
            self._best, self._since = remaining, obs.t
        if along + abs(obs.v_s) * dt >= run.straight_end(self._leg):  # one cycle's lead
            return self._enter_corner(obs, run)
        if self._beat.due(obs.t) or hemmed(obs, remaining):
            return self._refresh(obs, run)
        return []

    def _refresh(self, obs: Observation, run: Run) -> list[str]:
        """Translation and steering (§4.2): the run's length ahead (no further than the
        room perception leaves it), the leg's line."""
        self._beat.last = obs.t
        leg = run.legs[self._leg]
        along, left = leg.along(obs.x, obs.y)
        error = wrap(leg.direction - math.atan2(left, LOOKAHEAD) - obs.theta)
        ahead = run.remaining(self._leg, along)
        return translate_and_steer(ahead, error, obs.v_s, self.motion, obs.room)

    def _enter_corner(self, obs: Observation, run: Run) -> list[str]:
        """One turn through the corner: the clothoid pair at the current speed (§4.9)."""
        corner = run.turns[self._leg]
        speed = min(max(abs(obs.v_s), MIN_TURNING_SPEED), self.motion.speed)
        angle = wrap(run.legs[self._leg + 1].direction - obs.theta)
        self._phase = Phase.corner
        self._since = obs.t
        self._watch = Watch("turn", obs.t)
        self.reason = f"turning {math.degrees(angle):.0f}° through {at(*run.legs[self._leg].end)}"
        return [
            protocol.turn(
                math.degrees(angle),
                math.degrees(corner.angular_speed(speed)),
                math.degrees(corner.angular_accel(speed)),
            )
        ]

    def _corner(self, obs: Observation, run: Run) -> list[str]:
        assert self._watch is not None
        if not self._watch.over(obs):
            return []
        self._watch = None
        return self._enter_leg(obs, run, self._leg + 1)

    def _enter_last(self, obs: Observation, run: Run) -> list[str]:
        self._phase = Phase.last
        final = self._run == len(self._runs) - 1
        self._going = self._last_leg if final else GoTo(*run.legs[-1].end, self.motion)
        return self._finish(obs)

    def _finish(self, obs: Observation) -> list[str]:
        """Step the GoTo of the run's last leg (or, with no run at all, of the route's end)."""
        going = self._going or self._last_leg
        commands = going.step(obs)
        self.reason = going.reason
        if going.status is Status.failed:
            self.status = Status.failed
        elif going.status is Status.done:
            if going is self._last_leg:
                self.status = Status.done
            else:
                self._run += 1
                self._phase = Phase.aim
                self._going = None
                self._since = obs.t
        return commands
