"""Going to a point (§4.2): turn toward it, then move, steering on the way.

The translation process sends `m` with the distance still ahead and re-sends it every
`refresh` seconds (the paper's periodic "m"); the steering process, on the same beat,
measures the error between the heading to the target and the estimated heading and, when
it exceeds HEADING_THRESHOLD, sends a `t` by that correction at the angular speed of the
maximum permissible curvature for the current speed.
"""

from __future__ import annotations

import math
from enum import StrEnum

from ronde.angles import wrap
from ronde.supervisor.behaviours.behaviour import Observation, Status, at
from ronde.supervisor.behaviours.checks import check_finite, check_positive, check_rate
from ronde.supervisor.behaviours.motion import Watch, stopped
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


def steer(
    error: float, v_s: float, max_curvature: float, turn_speed: float, turn_accel: float
) -> str:
    """The steering process (§4.2): turn by the heading error at the angular speed of the
    maximum permissible curvature for the current speed, omega = c_max |v_s|, at most
    `turn_speed` (deg/s)."""
    omega = min(math.degrees(max_curvature * abs(v_s)), turn_speed)
    return protocol.turn(math.degrees(error), max(omega, MIN_STEER_SPEED), turn_accel)


class Phase(StrEnum):
    aim = "aim"  # stop, turn toward the target, or see that it is reached
    drive = "drive"  # move toward it, refreshing and steering
    face = "face"  # turn to the final heading


class GoTo:
    """Go to (x, y) and stop within `tolerance` of it, then face `heading` if given.

    `speed` m/s and `accel` m/s^2 for the move, `turn_speed` deg/s and `turn_accel` deg/s^2
    for turns, `heading` in radians, `max_curvature` in rad/m bounds steering corrections.
    Fails when it has not come PROGRESS closer for `timeout` seconds, or when the final
    turn takes longer than that.
    """

    name = "go-to"

    def __init__(
        self,
        x: float,
        y: float,
        speed: float,
        accel: float = 0.3,
        turn_speed: float = 45.0,
        tolerance: float = 0.15,
        heading: float | None = None,
        refresh: float = 1.0,
        turn_accel: float = 45.0,
        max_curvature: float = 1.0,
        timeout: float = 30.0,
    ) -> None:
        self.x = check_finite("x", x)
        self.y = check_finite("y", y)
        self.speed = check_rate("speed", speed, protocol.MOVE_LIMITS.speed, "m/s")
        self.accel = check_rate("accel", accel, protocol.MOVE_LIMITS.accel, "m/s^2")
        self.tolerance = check_positive("tolerance", tolerance, "metres")
        self.heading = None if heading is None else check_finite("heading", heading)
        self.refresh = check_positive("refresh", refresh, "seconds")
        self.max_curvature = check_positive("max_curvature", max_curvature, "rad/m")
        self.timeout = check_positive("timeout", timeout, "seconds")
        self.turn_speed = check_rate("turn_speed", turn_speed, protocol.TURN_LIMITS.speed, "deg/s")
        self.turn_accel = check_rate(
            "turn_accel", turn_accel, protocol.TURN_LIMITS.accel, "deg/s^2"
        )
        self.status = Status.running
        self.reason = f"going to {at(x, y)}"
        self._phase = Phase.aim
        self._turning: TurnTo | None = None
        self._watch: Watch | None = None  # the stop while aiming, the move while driving
        self._refreshed = -math.inf
        self._best = math.inf  # the closest it came, at time _since
        self._since = 0.0

    def step(self, obs: Observation) -> list[str]:
        if self.status is not Status.running:
            return []
        distance = math.hypot(self.x - obs.x, self.y - obs.y)
        if self._phase is not Phase.face and distance < self._best - PROGRESS:
            self._best, self._since = distance, obs.t
        if obs.t - self._since > self.timeout:
            if self._phase is Phase.face:
                return self._fail(f"final turn not over after {self.timeout:g} s")
            return self._fail(
                f"no progress toward {at(self.x, self.y)} for {self.timeout:g} s: "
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
        if distance <= self.tolerance:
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
            return [protocol.move(-distance * abs(math.cos(error)), self.speed, self.accel)]
        if abs(error) > ALIGN:
            self._turning = TurnTo(bearing, self.turn_speed, self.turn_accel)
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
        if obs.t - self._refreshed >= self.refresh - TIMING_SLACK:
            return self._refresh(obs, distance)
        return []

    def _refresh(self, obs: Observation, distance: float) -> list[str]:
        """The translation and steering processes of §4.2, every `refresh` seconds."""
        self._refreshed = obs.t
        dx, dy = self.x - obs.x, self.y - obs.y
        ahead = dx * math.cos(obs.theta) + dy * math.sin(obs.theta)
        commands = []
        if ahead > 0:
            commands.append(protocol.move(ahead, self.speed, self.accel))
        error = wrap(math.atan2(dy, dx) - obs.theta)
        if distance > STEER_RANGE and abs(error) > HEADING_THRESHOLD:
            commands.append(
                steer(error, obs.v_s, self.max_curvature, self.turn_speed, self.turn_accel)
            )
        return commands

    def _arrive(self, obs: Observation) -> list[str]:
        if self.heading is None:
            self.status = Status.done
            self.reason = f"arrived at {at(self.x, self.y)}"
            return []
        self._phase = Phase.face
        self._since = obs.t
        self._turning = TurnTo(self.heading, self.turn_speed, self.turn_accel)
        return self._face(obs)

    def _face(self, obs: Observation) -> list[str]:
        assert self._turning is not None
        commands = self._turning.step(obs)
        self.reason = self._turning.reason
        if self._turning.status is Status.done:
            self.status = Status.done
            self.reason = f"arrived at {at(self.x, self.y)}, {self._turning.reason}"
        return commands

    def _fail(self, reason: str) -> list[str]:
        self.status = Status.failed
        self.reason = reason
        return [protocol.stop()]
