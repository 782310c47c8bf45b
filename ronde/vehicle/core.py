"""The standard vehicle controller (§4): command interpreter, inner loop, translator.

`command` interprets the text protocol (§4.2); `step` runs one cycle of the inner loop
(§4.3-4.5) from the cumulative encoder counts: odometry, the twin move/turn machines, and
the wheel orders of the translator (§4.7-4.8).

Once a supervisor has sent its first heartbeat (`alive`), the vehicle watches for it: a
cycle SILENCE s of sim time after the last heartbeat or motion command (move, turn, stop)
stops both motions and reports a "stopped" event; the next heartbeat or motion command
is reported as "supervisor-heard". The events wait in `events` for the host to publish.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING, assert_never

from ronde import wire
from ronde.robot import OdometryNoise, RobotConfig
from ronde.vehicle import protocol
from ronde.vehicle.odometry import Odometry
from ronde.vehicle.profile import Profile
from ronde.vehicle.translator import Translator

if TYPE_CHECKING:
    from ronde.calibration import Calibration

MOVE_TOLERANCE = 0.002  # m: a move within this of d has arrived
TURN_TOLERANCE = math.radians(0.2)  # rad: a turn within this of d has arrived
DEFAULT_ROBOT = RobotConfig()  # frozen, so safe to share as a default
SILENCE = 1.0  # s of sim time without a word from a supervisor before the vehicle stops
HEARD = (protocol.Alive, protocol.Move, protocol.Turn, protocol.Stop)  # a supervisor's words


class VehicleCore:
    """One robot's vehicle controller: pure, driven by `command` and `step`."""

    def __init__(
        self,
        robot: RobotConfig = DEFAULT_ROBOT,
        noise: OdometryNoise | None = None,
        cycle: float = 0.080,
        pose: tuple[float, float, float] = (0.0, 0.0, 0.0),
        calibration: Calibration | None = None,
    ) -> None:
        """`calibration` gives the translator its geometry and the filter its noise rates,
        instead of the robot's nominal ones; `noise`, when given, is the filter's odometric
        error model whatever the calibration says."""
        self.translator = Translator(robot, calibration)
        if noise is None:
            noise = robot.noise if calibration is None else calibration.noise
        self.odometry = Odometry(noise, pose)
        self.last_move = protocol.MOVE_DEFAULTS
        self.last_turn = protocol.TURN_DEFAULTS
        self.move = Profile(cycle, MOVE_TOLERANCE, self.last_move.speed, self.last_move.accel)
        self.turn = Profile(
            cycle,
            TURN_TOLERANCE,
            math.radians(self.last_turn.speed),
            math.radians(self.last_turn.accel),
        )
        self.t = 0.0
        self.v_s = 0.0
        self.v_theta = 0.0
        self.increment: tuple[float, float] | None = None  # (dS, dtheta) of the last cycle
        self._counts: tuple[int, int] | None = None
        self.heard: float | None = None  # when a supervisor last spoke; None: none has yet
        self.stranded = False  # stopped for want of a supervisor
        self.events: list[wire.VehicleEvent] = []

    @property
    def pose(self) -> wire.Pose:
        """The current estimate as published on `vehicle/pose`."""
        x, y, theta = self.odometry.pose
        return wire.Pose(
            t=self.t,
            x=x,
            y=y,
            theta=theta,
            cov=self.odometry.cov_rows,
            v_s=self.v_s,
            v_theta=self.v_theta,
            move_state=self.move.state,
            turn_state=self.turn.state,
        )

    def command(self, text: str | bytes) -> wire.Reply:
        """Interpret one command string (§4.2); a bad one changes nothing and says why."""
        try:
            command = protocol.parse(text)
        except ValueError as exc:
            return wire.Reply(ok=False, error=str(exc))
        return self.apply(command)

    def apply(self, command: protocol.Command) -> wire.Reply:
        """Carry out one parsed command; one refused changes nothing and says why."""
        try:
            reply = self._apply(command)
        except ValueError as exc:
            return wire.Reply(ok=False, error=str(exc))
        if isinstance(command, HEARD) and (self.heard is not None or reply.command == "alive"):
            self.heard = self.t
            if self.stranded:
                self.stranded = False
                self._event("supervisor-heard", {"command": reply.command})
        return reply

    def _event(self, kind: str, detail: dict[str, object]) -> None:
        self.events.append(wire.VehicleEvent(t=self.t, kind=kind, detail=detail))

    def _watch(self) -> None:
        """Stop, once, when the supervisor has been silent for SILENCE s."""
        if self.heard is None or self.stranded or self.t - self.heard < SILENCE - 1e-9:
            return
        self.move.stop()
        self.turn.stop()
        self.stranded = True
        why = f"no command or heartbeat from a supervisor for {SILENCE:g} s"
        self._event("stopped", {"reason": why, "heard": self.heard})

    def step(self, encoders: wire.Encoders) -> tuple[wire.Motors, wire.Pose]:
        """One cycle from cumulative encoder counts: the wheel orders and the new estimate.

        The first call only latches the counts (`increment` None). ValueError if time does
        not advance.
        """
        counts = (encoders.left, encoders.right)
        if self._counts is None:
            self._counts = counts
            self.t = encoders.t
            self.increment = None
            return wire.Motors(t=encoders.t, left=0.0, right=0.0), self.pose
        dt = encoders.t - self.t
        if not dt > 0:
            raise ValueError(f"encoder time {encoders.t} does not follow {self.t}")
        dS, dth = self.translator.displacement(
            counts[0] - self._counts[0], counts[1] - self._counts[1]
        )
        self._counts = counts
        self.t = encoders.t
        self.increment = (dS, dth)
        self.odometry.predict(dS, dth)  # §4.4-4.5
        self.v_s, self.v_theta = dS / dt, dth / dt  # §4.4: S' = dS / dT
        self._watch()
        order_s = self.move.step(dS, self.v_s)
        order_theta = self.turn.step(dth, self.v_theta)
        left_order, right_order = self.translator.motor_orders(order_s, order_theta)
        return wire.Motors(t=encoders.t, left=left_order, right=right_order), self.pose

    def _apply(self, command: protocol.Command) -> wire.Reply:
        match command:
            case protocol.Move():
                self.last_move = motion = protocol.fill(command, self.last_move)
                self.move.command(motion.d, motion.speed, motion.accel)
                return self._motion_reply("move", motion)
            case protocol.Turn():
                self.last_turn = motion = protocol.fill(command, self.last_turn)
                self.turn.command(
                    math.radians(motion.d), math.radians(motion.speed), math.radians(motion.accel)
                )
                return self._motion_reply("turn", motion)
            case protocol.Stop():
                self.move.stop()
                self.turn.stop()
                return wire.Reply(ok=True, command="stop")
            case protocol.Alive():
                return wire.Reply(ok=True, command="alive")
            case protocol.GetEstPos():
                return self._pose_reply("GetEstPos")
            case protocol.GetEstSpeed():
                return wire.Reply(
                    ok=True, command="GetEstSpeed", v_s=self.v_s, v_theta=self.v_theta
                )
            case protocol.CorrectPos():
                try:
                    self.odometry.correct(command.innovation, command.gain)
                except ValueError as exc:
                    raise protocol.ProtocolError(f"CorrectPos refused: {exc}") from None
                return self._pose_reply("CorrectPos")
            case protocol.ResetPos():
                self.odometry.reset(command.pose, command.covariance)
                return self._pose_reply("ResetPos")
            case _:
                assert_never(command)

    @staticmethod
    def _motion_reply(name: str, motion: protocol.Motion) -> wire.Reply:
        return wire.Reply(ok=True, command=name, d=motion.d, speed=motion.speed, accel=motion.accel)

    def _pose_reply(self, name: str) -> wire.Reply:
        x, y, theta = self.odometry.pose
        return wire.Reply(ok=True, command=name, x=x, y=y, theta=theta, cov=self.odometry.cov_rows)
