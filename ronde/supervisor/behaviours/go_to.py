"""Going to a point (§4.2): turn toward it, then move, steering on the way.

The translation process sends `m` with the distance still ahead and re-sends it every
`refresh` seconds (the paper's periodic "m"); the steering process, on the same beat,
measures the error between the heading to the target and the estimated heading and, when
it exceeds HEADING_THRESHOLD, sends a `t` by that correction at the angular speed of the
maximum permissible curvature for the current speed. Where perception knows of an obstacle
closer than that (the observation's `room`, ronde.supervisor.ahead) the move goes no
further than the room, no faster than it can stop within it, and is re-sent every cycle;
with no room left a moving robot is stopped, and waits.
"""

from __future__ import annotations

import math
from enum import StrEnum

from ronde.angles import wrap
from ronde.checks import check_finite
from ronde.motion import DEFAULT_MOTION, MotionOptions
from ronde.supervisor.ahead import LATENCY, stopping_speed
from ronde.supervisor.behaviours.behaviour import Behaviour, Observation, Status, at
from ronde.supervisor.behaviours.motion import STILL_SPEED, Watch, stopped
from ronde.supervisor.behaviours.turn_to import TurnTo
from ronde.vehicle import protocol

ALIGN = math.radians(5.0)  # a larger heading error is turned away on the spot first
HEADING_THRESHOLD = math.radians(2.0)  # a larger error gets a steering correction
STEER_RANGE = 0.5  # m: closer to the target, the bearing is too noisy to steer by
PROGRESS = 0.05  # m: getting this much closer counts as progress
MIN_STEER_SPEED = 1.0  # deg/s: the slowest correction, when barely moving
TIMING_SLACK = 1e-6  # s: refresh periods are sums of cycle times
REVERSE_ANGLE = math.radians(150.0)  # a target this far behind and close is backed up to
REVERSE_RANGE = 1.5  # m: no room to turn in front of an obstacle; a short way back is
MIN_SPEED = 0.02  # m/s: a move slower than this is no move


def translate_and_steer(
    ahead: float,
    error: float | None,
    v_s: float,
    motion: MotionOptions,
    room: float | None = None,
) -> list[str]:
    """The translation and steering processes of §4.2 on one beat: `m` by the distance
    `ahead` when there is some, and, when the heading error (None: not steering) exceeds
    HEADING_THRESHOLD, `t` by it at the angular speed of the maximum permissible curvature
    for the current speed, omega = c_max |v_s|, at most `turn_speed`. With `room` (m the
    robot may drive on), the move is cut to the room left once the robot has run on at its
    speed for ahead.LATENCY, at a speed it can stop from within that; with none left,
    `stop` when it moves."""
    commands: list[str] = []
    speed = motion.speed
    if room is not None and ahead > 0:
        left = room - abs(v_s) * LATENCY
        ahead, speed = min(ahead, left), min(speed, stopping_speed(left, motion.accel))
        if speed < MIN_SPEED and abs(v_s) > STILL_SPEED:
            commands.append(protocol.stop())
    if ahead > 0 and speed >= MIN_SPEED:
        commands.append(protocol.move(ahead, speed, motion.accel))
    if error is not None and abs(error) > HEADING_THRESHOLD:
        omega = min(math.degrees(motion.max_curvature * abs(v_s)), motion.turn_speed)
        speed = max(omega, MIN_STEER_SPEED)
        commands.append(protocol.turn(math.degrees(error), speed, motion.turn_accel))
    return commands


def hemmed(obs: Observation, ahead: float) -> bool:
    """Whether an obstacle perception knows of leaves the robot less room than the `ahead`
    metres it is to move (its move is then re-sent every cycle)."""
    return obs.room is not None and obs.room < ahead


class Beat:
    """The periodic "m" of §4.2: a refresh is due `period` seconds after the last one."""

    def __init__(self, period: float) -> None:
        self.period = period
        self.last = -math.inf

    def due(self, t: float) -> bool:
        return t - self.last >= self.period - TIMING_SLACK


class Phase(StrEnum):
    aim = "aim"  # stop, turn toward the target, or see that it is reached
    drive = "drive"  # move toward it, refreshing and steering
    face = "face"  # turn to the final heading


class GoTo(Behaviour):
    """Go to (x, y) and stop within the motion's `tolerance` of it, then face `heading`
    (radians) if given, moving and turning as `motion` says.

    Fails when it has not come PROGRESS closer for the motion's `timeout`, or when the final
    turn takes longer than that.
    """

    name = "go-to"

    def __init__(
        self,
        x: float,
        y: float,
        motion: MotionOptions = DEFAULT_MOTION,
        heading: float | None = None,
    ) -> None:
        self.x = check_finite("x", x)
        self.y = check_finite("y", y)
        self.motion = motion
        self.heading = None if heading is None else check_finite("heading", heading)
        super().__init__(f"going to {at(x, y)}")
        self._phase = Phase.aim
        self._turning: TurnTo | None = None
        self._watch: Watch | None = None  # the stop while aiming, the move while driving
        self._beat = Beat(motion.refresh)
        self._best = math.inf  # the closest it came, at time _since
        self._since = 0.0

    def update(self, obs: Observation) -> list[str]:
        distance = math.hypot(self.x - obs.x, self.y - obs.y)
        if self._phase is not Phase.face and distance < self._best - PROGRESS:
            self._best, self._since = distance, obs.t
        if obs.t - self._since > self.motion.timeout:
            if self._phase is Phase.face:
                return self.stop(f"final turn not over after {self.motion.timeout:g} s")
            return self.stop(
                f"no progress toward {at(self.x, self.y)} for {self.motion.timeout:g} s: "
                f"still {distance:.2f} m away"
            )
        if self._phase is Phase.aim:
            return self._aim(obs, distance)
        if self._phase is Phase.drive:
            return self._drive(obs, distance)
        return self._face(obs)

    def _aim(self, obs: Observation, distance: float) -> list[str]:
        if self._turning is not None:
            commands = self._turning.step(obs)
            if self._turning.status is Status.running:
                return commands
            self._turning = None
        if self._watch is not None:
            if not self._watch.over(obs):
                return []
            self._watch = None
        if distance <= self.motion.tolerance:
            if stopped(obs):
                return self._arrive(obs)
            self._watch = Watch("move", obs.t)
            self.reason = f"stopping at {at(self.x, self.y)}"
            return [protocol.stop()]
        bearing = math.atan2(self.y - obs.y, self.x - obs.x)
        error = wrap(bearing - obs.theta)
        if abs(error) > REVERSE_ANGLE and distance <= REVERSE_RANGE:
            self._watch = Watch("move", obs.t)
            self.reason = f"backing up {distance:.2f} m to {at(self.x, self.y)}"
            return [
                protocol.move(
                    -distance * abs(math.cos(error)), self.motion.speed, self.motion.accel
                )
            ]
        if abs(error) > ALIGN:
            self._turning = TurnTo(bearing, self.motion)
            self.reason = f"turning {math.degrees(error):.0f}° toward {at(self.x, self.y)}"
            return self._turning.step(obs)
        self._phase = Phase.drive
        self._watch = Watch("move", obs.t)
        self.reason = f"moving {distance:.2f} m to {at(self.x, self.y)}"
        return self._refresh(obs, distance)

    def _drive(self, obs: Observation, distance: float) -> list[str]:
        assert self._watch is not None
        if self._watch.over(obs):  # the move ended: arrived, or short, or beside the target
            self._phase = Phase.aim
            self._watch = None
            return self._aim(obs, distance)
        if self._beat.due(obs.t) or hemmed(obs, self._ahead(obs)):
            return self._refresh(obs, distance)
        return []

    def _ahead(self, obs: Observation) -> float:
        """How far the target is ahead along the robot's heading."""
        return (self.x - obs.x) * math.cos(obs.theta) + (self.y - obs.y) * math.sin(obs.theta)

    def _refresh(self, obs: Observation, distance: float) -> list[str]:
        """The translation and steering processes of §4.2, every `refresh` seconds (every
        cycle while an obstacle hems the move in)."""
        self._beat.last = obs.t
        dx, dy = self.x - obs.x, self.y - obs.y
        error = wrap(math.atan2(dy, dx) - obs.theta) if distance > STEER_RANGE else None
        return translate_and_steer(self._ahead(obs), error, obs.v_s, self.motion, obs.room)

    def _arrive(self, obs: Observation) -> list[str]:
        if self.heading is None:
            self.status = Status.done
            self.reason = f"arrived at {at(self.x, self.y)}"
            return []
        self._phase = Phase.face
        self._since = obs.t
        self._turning = TurnTo(self.heading, self.motion)
        return self._face(obs)

    def _face(self, obs: Observation) -> list[str]:
        assert self._turning is not None
        commands = self._turning.step(obs)
        self.reason = self._turning.reason
        if self._turning.status is Status.done:
            self.status = Status.done
            self.reason = f"arrived at {at(self.x, self.y)}, {self._turning.reason}"
        return commands
