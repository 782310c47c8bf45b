"""The standard vehicle controller core (§4): commands, cycles, replies, closed loops."""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass, field

import msgspec
import numpy as np
import pytest

from ronde import wire
from ronde.robot import OdometryNoise, RobotConfig
from ronde.vehicle.core import VehicleCore

ROBOT = RobotConfig()
K = ROBOT.metres_per_count
CYCLE = 0.08


@dataclass
class Wheels:
    """Perfect power wheels: each follows its order within its acceleration limit.

    Encoder counts are the rim travel over K. `accel` may differ per wheel to unbalance
    the start of a motion.
    """

    accel: tuple[float, float] = (ROBOT.max_wheel_accel, ROBOT.max_wheel_accel)
    t: float = 0.0
    speed: list[float] = field(default_factory=lambda: [0.0, 0.0])
    travel: list[float] = field(default_factory=lambda: [0.0, 0.0])
    order: tuple[float, float] = (0.0, 0.0)

    def tick(self) -> wire.Encoders:
        for i in range(2):
            step = self.accel[i] * CYCLE
            previous = self.speed[i]
            self.speed[i] += min(max(self.order[i] - previous, -step), step)
            self.travel[i] += (previous + self.speed[i]) / 2 * CYCLE
        self.t = round(self.t + CYCLE, 9)
        return wire.Encoders(
            t=self.t, left=round(self.travel[0] / K), right=round(self.travel[1] / K)
        )

    def pose(self, start_theta: float = 0.0) -> float:
        """The true heading change, from rim travel."""
        return start_theta + (self.travel[1] - self.travel[0]) / ROBOT.wheel_base


@dataclass
class Bench:
    core: VehicleCore = field(default_factory=VehicleCore)
    wheels: Wheels = field(default_factory=Wheels)
    poses: list[wire.Pose] = field(default_factory=list)
    motors: list[wire.Motors] = field(default_factory=list)

    def __post_init__(self) -> None:
        self.core.step(self.wheels.tick())

    def run(self, cycles: int) -> wire.Pose:
        for _ in range(cycles):
            motors, pose = self.core.step(self.wheels.tick())
            self.wheels.order = (motors.left, motors.right)
            self.motors.append(motors)
            self.poses.append(pose)
        return self.poses[-1]

    def ok(self, text: str) -> wire.Reply:
        reply = self.core.command(text)
        assert reply.ok, reply.error
        return reply


def snapshot(core: VehicleCore) -> tuple:
    """Everything a command could change."""
    profiles = tuple(
        (p.state, p.s, p.target, p.speed, p.accel, p.order, p.stopping)
        for p in (core.move, core.turn)
    )
    return (
        msgspec.json.encode(core.pose),
        core.odometry.covariance.tobytes(),
        profiles,
        core.last_move,
        core.last_turn,
    )


def test_first_step_only_latches_the_counts() -> None:
    core = VehicleCore()
    motors, pose = core.step(wire.Encoders(t=3.2, left=123456, right=-98765))
    assert (motors.t, motors.left, motors.right) == (3.2, 0.0, 0.0)
    assert (pose.t, pose.x, pose.y, pose.theta, pose.v_s, pose.v_theta) == (3.2, 0, 0, 0, 0, 0)
    motors, pose = core.step(wire.Encoders(t=3.28, left=123456 + 1000, right=-98765 + 1000))
    assert pose.x == pytest.approx(1000 * K)
    assert pose.v_s == pytest.approx(1000 * K / 0.08)
    assert pose.t == 3.28
    assert motors.t == 3.28


def test_step_integrates_a_turn_on_the_spot() -> None:
    core = VehicleCore(pose=(1.0, 2.0, 0.5))
    core.step(wire.Encoders(t=0.0, left=0, right=0))
    _, pose = core.step(wire.Encoders(t=0.08, left=-600, right=600))
    dth = 1200 * K / ROBOT.wheel_base
    assert (pose.x, pose.y) == (1.0, 2.0)
    assert pose.theta == pytest.approx(0.5 + dth)
    assert pose.v_theta == pytest.approx(dth / 0.08)
    assert pose.cov[2][2] == pytest.approx(ROBOT.noise.k_rot * dth)


def test_time_must_advance() -> None:
    core = VehicleCore()
    core.step(wire.Encoders(t=1.0, left=0, right=0))
    with pytest.raises(ValueError, match="does not follow"):
        core.step(wire.Encoders(t=1.0, left=5, right=5))


def test_pose_is_the_wire_pose() -> None:
    bench = Bench()
    bench.ok("m 0.5")
    pose = bench.run(3)
    decoded = wire.decode(wire.encode(pose), wire.Pose)
    assert decoded == pose
    assert (pose.move_state, pose.turn_state) == ("ACCEL", "HOLD")
    assert bench.core.pose == pose


def test_move_and_turn_replies_and_keep_last_values() -> None:
    core = VehicleCore()
    reply = core.command("m")
    assert (reply.ok, reply.command, reply.d, reply.speed, reply.accel) == (
        True,
        "move",
        1.0,
        0.3,
        0.3,
    )
    assert core.command("mo 2, 0.5").d == 2.0
    assert (core.command("move").d, core.command("mov").speed, core.command("m").accel) == (
        2.0,
        0.5,
        0.3,
    )
    reply = core.command("T")
    assert (reply.command, reply.d, reply.speed, reply.accel) == ("turn", 90.0, 45.0, 45.0)
    reply = core.command("tu -30, 20, 40")
    assert (reply.d, reply.speed, reply.accel) == (-30.0, 20.0, 40.0)
    reply = core.command("turn 10")
    assert (reply.d, reply.speed, reply.accel) == (10.0, 20.0, 40.0)
    assert core.turn.target == pytest.approx(math.radians(10.0))
    assert core.turn.speed == pytest.approx(math.radians(20.0))
    assert core.turn.accel == pytest.approx(math.radians(40.0))
    assert (core.move.target, core.move.speed, core.move.accel) == (2.0, 0.5, 0.3)


def test_get_est_pos_and_speed_replies() -> None:
    bench = Bench()
    bench.ok("m 3, 0.4")
    pose = bench.run(30)
    reply = bench.ok("GetEstPos")
    assert reply.command == "GetEstPos"
    assert (reply.x, reply.y, reply.theta, reply.cov) == (pose.x, pose.y, pose.theta, pose.cov)
    reply = bench.ok("getestspeed")
    assert reply.command == "GetEstSpeed"
    assert reply.v_s == pytest.approx(0.4, abs=0.01)
    assert reply.v_theta == pytest.approx(0.0, abs=0.01)


def test_reset_pos_sets_pose_and_optionally_covariance() -> None:
    bench = Bench()
    bench.ok("m 1")
    bench.run(20)
    cov = bench.core.pose.cov
    reply = bench.ok("ResetPos [4, 5, 3.5]")
    assert (reply.command, reply.x, reply.y) == ("ResetPos", 4.0, 5.0)
    assert reply.theta == pytest.approx(3.5 - 2 * math.pi)
    assert reply.cov == cov
    reply = bench.ok("ResetPos [0, 0, 0], [[0.01,0,0],[0,0.02,0],[0,0,0.003]]")
    assert bench.core.pose.cov == [[0.01, 0, 0], [0, 0.02, 0], [0, 0, 0.003]]
    pose = bench.run(1)
    assert pose.x > 0.0  # odometry carries on from the new pose
    assert bench.core.move.state in ("MOVE", "ACCEL")  # the motion is not disturbed


def test_correct_pos_applies_the_innovation_and_gain() -> None:
    bench = Bench()
    bench.ok("m 1")
    pose = bench.run(20)
    C = np.array(pose.cov)
    reply = bench.ok("CorrectPos [0.1, -0.2, 0.02], [[0.5,0,0],[0,0.5,0],[0,0,0.5]]")
    assert reply.command == "CorrectPos"
    assert (reply.x, reply.y, reply.theta) == pytest.approx(
        (pose.x + 0.05, pose.y - 0.1, pose.theta + 0.01)
    )
    assert np.allclose(reply.cov, C / 2)


def test_correct_pos_refused_when_the_covariance_would_not_stay_positive() -> None:
    bench = Bench()
    bench.ok("m 1")
    bench.run(20)
    before = snapshot(bench.core)
    reply = bench.core.command("CorrectPos [0.1, 0, 0], [[1,0,0],[0,1,0],[0,0,1]]")
    assert not reply.ok
    assert "CorrectPos refused: corrected covariance C - K C must be positive definite" in (
        reply.error or ""
    )
    assert snapshot(bench.core) == before


BAD = [
    "",
    "fly 3",
    "m 1, 2, 3, 4",
    "m 200",
    "m 1, 0",
    "m nan",
    "t 90, 200",
    "t 90, 45, abc",
    "stop please",
    "GetEstPos now",
    "CorrectPos [1, 2], [[1,0,0],[0,1,0],[0,0,1]]",
    "CorrectPos [1, 2, 3], [[2,0,0],[0,2,0],[0,0,2]]",
    "CorrectPos [1, 2, 3], [[0.5,0.1,0],[0,0.5,0],[0,0,0.5]]",
    "ResetPos [1, 2, 3], [[1,0,0],[0,-1,0],[0,0,1]]",
    "ResetPos [1, 2, null]",
    "m 1\x07",
    "m " + "9" * 300,
]


@pytest.mark.parametrize("text", BAD)
def test_every_refusal_changes_nothing(text: str) -> None:
    bench = Bench()
    bench.ok("m 2, 0.4")
    bench.ok("t 30")
    bench.run(12)
    before = snapshot(bench.core)
    reply = bench.core.command(text)
    assert not reply.ok
    assert reply.error
    assert snapshot(bench.core) == before


def test_non_utf8_command_is_refused() -> None:
    core = VehicleCore()
    before = snapshot(core)
    reply = core.command(b"m \xc3\x28")
    assert not reply.ok
    assert "not UTF-8" in (reply.error or "")
    assert snapshot(core) == before


def test_a_move_drives_straight_to_d_and_holds() -> None:
    bench = Bench()
    bench.ok("m 1.5, 0.5, 0.5")
    bench.run(100)
    states = [p.move_state for p in bench.poses]
    phases = [s for i, s in enumerate(states) if i == 0 or states[i - 1] != s]
    assert phases == ["ACCEL", "MOVE", "DECCEL", "HOLD"]
    pose = bench.poses[-1]
    assert pose.x == pytest.approx(1.5, abs=0.003)
    assert abs(pose.y) < 1e-3
    assert all(p.turn_state == "HOLD" for p in bench.poses)


def test_a_turn_reaches_its_angle_in_degrees() -> None:
    bench = Bench()
    bench.ok("t -90, 60, 90")
    pose = bench.run(60)
    assert pose.theta == pytest.approx(math.radians(-90), abs=math.radians(0.3))
    assert (pose.x, pose.y) == pytest.approx((0.0, 0.0), abs=1e-3)
    assert pose.turn_state == "HOLD"


def test_a_square_comes_back_to_the_start() -> None:
    bench = Bench()
    for _ in range(4):
        bench.ok("m 2, 0.5, 0.5")
        bench.run(80)
        bench.ok("t 90, 60, 90")
        bench.run(50)
    pose = bench.poses[-1]
    assert (pose.x, pose.y) == pytest.approx((0.0, 0.0), abs=0.02)
    assert math.cos(pose.theta) == pytest.approx(1.0, abs=1e-4)


def test_heading_hold_corrects_an_unbalanced_start() -> None:
    bench = Bench(wheels=Wheels(accel=(2.0, 0.6)))  # the right wheel lags when starting
    bench.ok("m 2, 0.6, 1.5")
    bench.run(10)
    disturbed = max(abs(p.theta) for p in bench.poses)
    assert disturbed > math.radians(1.0)
    assert bench.core.turn.state == "HOLD"
    pose = bench.run(80)
    assert abs(pose.theta) < math.radians(0.1)
    assert abs(bench.wheels.pose()) < math.radians(0.1)


def test_stop_mid_move_brakes_within_the_braking_distance() -> None:
    bench = Bench()
    bench.ok("m 10, 0.8, 0.5")
    bench.run(40)
    assert bench.core.move.state == "MOVE"
    at_stop = bench.poses[-1].x
    assert bench.ok("stop").command == "stop"
    pose = bench.run(60)
    travelled = pose.x - at_stop
    assert travelled <= 0.8**2 / (2 * 0.5) + 0.8 * CYCLE + 0.01
    assert (pose.move_state, pose.turn_state) == ("HOLD", "HOLD")
    assert max(p.x for p in bench.poses) - pose.x < 1e-3  # held where it came to rest


def test_repeating_m_resets_the_accumulated_distance() -> None:
    bench = Bench()
    bench.ok("m 2, 0.5")
    for _ in range(5):
        bench.run(15)
        bench.ok("m")
        assert bench.core.move.s == 0.0
    assert all(p.move_state in ("ACCEL", "MOVE") for p in bench.poses)
    start = bench.poses[-1].x
    pose = bench.run(80)
    assert pose.x - start == pytest.approx(2.0, abs=0.01)


def test_motors_are_scaled_to_the_wheel_limit() -> None:
    bench = Bench()
    bench.ok("m 20, 1.5, 2")
    bench.ok("t 3600, 180, 360")
    bench.run(30)
    fastest = max(max(abs(m.left), abs(m.right)) for m in bench.motors)
    assert fastest == pytest.approx(ROBOT.max_wheel_speed)


def test_covariance_grows_along_a_move() -> None:
    bench = Bench(core=VehicleCore(noise=OdometryNoise(k_s=1e-3, k_drift=1e-3, k_rot=1e-3)))
    bench.ok("m 3, 0.5, 0.5")
    bench.run(100)
    traces = [np.trace(p.cov) for p in bench.poses]
    assert all(b >= a for a, b in itertools.pairwise(traces))
    assert bench.poses[-1].cov[1][1] > bench.poses[20].cov[1][1] > 0.0


def test_without_a_heartbeat_the_vehicle_never_stops_on_its_own() -> None:
    bench = Bench()
    bench.ok("m 5, 0.5, 0.5")
    bench.run(40)  # 3.2 s, no heartbeat ever: a vehicle driven by hand
    assert bench.poses[-1].move_state == "MOVE"
    assert bench.core.events == []


def test_a_silent_supervisor_stops_the_vehicle_after_one_second_and_it_says_so() -> None:
    bench = Bench()
    assert bench.ok("alive").command == "alive"
    bench.ok("m 5, 0.5, 0.5")  # heard at t = 0.08
    for _ in range(5):  # a heartbeat every 0.4 s for 2 s: it drives on
        bench.run(5)
        bench.ok("alive")
    heard = bench.core.t
    assert bench.poses[-1].move_state == "MOVE" and bench.core.events == []
    bench.run(12)  # 0.96 s of silence
    assert bench.poses[-1].move_state == "MOVE"
    bench.run(1)  # 1.04 s: it stops, and says why, once
    (event,) = bench.core.events
    assert (event.kind, event.t) == ("stopped", pytest.approx(heard + 1.04))
    assert event.detail == {
        "reason": "no command or heartbeat from a supervisor for 1 s",
        "heard": pytest.approx(heard),
    }
    bench.run(60)
    assert bench.poses[-1].move_state == "HOLD" and bench.poses[-1].v_s == 0.0
    assert len(bench.core.events) == 1
    bench.ok("alive")  # a supervisor again
    assert bench.core.events[-1].kind == "supervisor-heard"


def test_questions_do_not_keep_the_vehicle_going() -> None:
    bench = Bench()
    bench.ok("alive")
    bench.ok("m 5, 0.5, 0.5")
    for _ in range(14):
        bench.run(1)
        bench.ok("GetEstSpeed")
        bench.ok("GetEstPos")
    assert [e.kind for e in bench.core.events] == ["stopped"]
