"""Behaviours closing the loop through an ideal unicycle that obeys the text protocol."""

from __future__ import annotations

import dataclasses
import math
import re
from collections.abc import Callable

import numpy as np
import pytest

from ronde import wire
from ronde.motion import MotionOptions
from ronde.robot import RobotConfig
from ronde.supervisor import ahead
from ronde.supervisor.behaviours import FollowRoute, GoTo, Hold, Observation, Status
from ronde.supervisor.behaviours.behaviour import Behaviour
from ronde.supervisor.clothoid import clothoid_turn, sharpness_for

CYCLE = 0.08  # s, the vehicle controller's cycle (§2.1)
ROBOT = RobotConfig()
FRONT = ROBOT.length - ROBOT.rear_overhang  # m from the wheel axis to the body's front
COMMAND = re.compile(r"(?P<word>[mt]) (?P<d>-?\d+\.\d{3}), (?P<v>\d+\.\d{3}), (?P<a>\d+\.\d{3})")
LIMITS = {"m": (100.0, 1.5, 2.0), "t": (3600.0, 180.0, 360.0)}


class Axis:
    """One trapezoid profile: go `left` further, at most `top` fast, ramping at `ramp`."""

    def __init__(self) -> None:
        self.left, self.speed, self.top, self.ramp, self.state = 0.0, 0.0, 1.0, 1.0, "HOLD"

    def command(self, d: float, top: float, ramp: float) -> None:
        self.left, self.top, self.ramp = d, top, ramp

    def stop(self) -> None:
        self.left = math.copysign(self.speed**2 / (2 * self.ramp), self.speed)

    def step(self, dt: float) -> float:
        wanted = math.copysign(min(self.top, math.sqrt(2 * self.ramp * abs(self.left))), self.left)
        speed = self.speed + min(max(wanted - self.speed, -self.ramp * dt), self.ramp * dt)
        ds = (self.speed + speed) / 2 * dt
        if ds * self.left > 0 and abs(ds) >= abs(self.left):  # arrives: exactly at d
            ds, speed = self.left, 0.0
        slower = abs(speed) < abs(self.speed)
        self.left, self.speed = self.left - ds, speed
        moving = self.speed != 0.0 or self.left != 0.0
        full = abs(self.speed) >= self.top
        self.state = "HOLD" if not moving else "DECCEL" if slower else "MOVE" if full else "ACCEL"
        return ds


class Unicycle:
    """An ideal robot: its estimate is the truth; commands act from the next cycle."""

    def __init__(self, x: float = 0.0, y: float = 0.0, theta: float = 0.0) -> None:
        self.t, self.x, self.y, self.theta = 0.0, x, y, theta
        self.move, self.turn = Axis(), Axis()
        self.sent: list[str] = []

    def send(self, commands: list[str]) -> None:
        self.sent += commands
        for text in commands:
            if text == "stop":
                self.move.stop()
                self.turn.stop()
                continue
            match = COMMAND.fullmatch(text)
            assert match, f"not a full m/t command: {text!r}"
            d, v, a = (float(match[k]) for k in "dva")
            d_max, v_max, a_max = LIMITS[match["word"]]
            assert abs(d) <= d_max and 0 < v <= v_max and 0 < a <= a_max, text
            if match["word"] == "m":
                self.move.command(d, v, a)
            else:
                self.turn.command(*map(math.radians, (d, v, a)))

    def step(self) -> None:
        ds, dtheta = self.move.step(CYCLE), self.turn.step(CYCLE)
        self.x += ds * math.cos(self.theta + dtheta / 2)
        self.y += ds * math.sin(self.theta + dtheta / 2)
        self.theta += dtheta
        self.t += CYCLE

    def observe(self) -> Observation:
        pose = (self.t, self.x, self.y, self.theta)
        return Observation(
            *pose, self.move.speed, self.turn.speed, self.move.state, self.turn.state
        )


def run(behaviour: Behaviour, robot: Unicycle, until: float, lag: int = 0) -> list[Observation]:
    """Cycle until the behaviour ends or sim time `until`, the behaviour seeing the robot
    `lag` cycles late: what the robot went through."""
    seen = [robot.observe()]
    while behaviour.status is Status.running and robot.t < until:
        robot.send(behaviour.step(seen[max(len(seen) - 1 - lag, 0)]))
        robot.step()
        seen.append(robot.observe())
    return seen


def distance_to_segment(p: np.ndarray, a: tuple[float, float], b: tuple[float, float]) -> float:
    a_, b_ = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    u = np.clip((p - a_) @ (b_ - a_) / ((b_ - a_) @ (b_ - a_)), 0.0, 1.0)
    return float(np.linalg.norm(p - (a_ + u * (b_ - a_))))


@pytest.mark.parametrize(
    "target",
    [(3.0, 2.0), (-3.0, 2.0), (-3.0, -2.0), (3.0, -2.0), (-2.5, 0.0), (0.0, 0.4), (12.0, -0.3)],
)
def test_go_to_reaches_targets_all_around(target: tuple[float, float]) -> None:
    robot = Unicycle()
    go = GoTo(*target, MotionOptions(speed=0.5))
    seen = run(go, robot, until=120.0)
    assert go.status is Status.done, go.reason
    assert math.hypot(robot.x - target[0], robot.y - target[1]) <= go.motion.tolerance
    assert abs(seen[-1].v_s) < 0.02
    assert robot.t < 2 * math.hypot(*target) / 0.5 + 15.0  # no dawdling or oscillating


def test_go_to_ends_facing_the_heading() -> None:
    robot = Unicycle(1.0, 1.0, 2.0)
    go = GoTo(4.0, -1.0, MotionOptions(speed=0.6), heading=math.radians(-120.0))
    run(go, robot, until=120.0)
    assert go.status is Status.done, go.reason
    assert math.hypot(robot.x - 4.0, robot.y + 1.0) <= go.motion.tolerance
    assert abs(math.remainder(robot.theta - math.radians(-120.0), 2 * math.pi)) < math.radians(2)


def test_straight_route_passes_each_corner() -> None:
    points = [(4.0, 0.0), (4.0, 3.0), (1.0, 3.0)]
    robot = Unicycle()
    route = FollowRoute(points, MotionOptions(speed=0.5))
    seen = run(route, robot, until=200.0)
    assert route.status is Status.done, route.reason
    path = np.array([(o.x, o.y) for o in seen])
    for corner in points:
        assert np.min(np.hypot(*(path - corner).T)) <= 0.2


def corner_clearance(deflection: float, speed: float) -> float:
    """How far the clothoid pair of FollowRoute's defaults passes from its corner."""
    turn = clothoid_turn(deflection, sharpness_for(math.radians(45.0), speed), 1.0)
    s = np.linspace(0.0, turn.length / 2, 2001)
    theta = np.concatenate([[0.0], np.cumsum(turn.curvature((s[1:] + s[:-1]) / 2) * np.diff(s))])
    middle = (np.trapezoid(np.cos(theta), s), np.trapezoid(np.sin(theta), s))
    return math.hypot(middle[0] - turn.tangent_length, middle[1])


def test_clothoid_route_turns_while_moving_close_to_the_polyline() -> None:
    points = [(5.0, 0.0), (5.0, 4.0), (0.0, 4.0)]
    polyline = [(0.0, 0.0), *points]
    robot = Unicycle()
    route = FollowRoute(points, MotionOptions(speed=0.5), procedure="clothoid")
    seen = run(route, robot, until=200.0)
    assert route.status is Status.done, route.reason
    assert math.hypot(robot.x - 0.0, robot.y - 4.0) <= 0.15
    path = np.array([(o.x, o.y) for o in seen])
    legs = list(zip(polyline, points, strict=False))
    assert max(min(distance_to_segment(p, a, b) for a, b in legs) for p in path) < 0.5
    clearance = corner_clearance(math.pi / 2, 0.5)
    for corner in points[:2]:
        assert np.min(np.hypot(*(path - corner).T)) == pytest.approx(clearance, abs=0.05)
    first = next(i for i, o in enumerate(seen) if o.x >= 1.0)
    last = next(i for i, o in enumerate(seen) if o.y > 3.0 and o.x <= 2.0)
    assert min(o.v_s for o in seen[first:last]) > 0.45  # no stop at either corner


def test_hold_returns_after_a_push() -> None:
    robot = Unicycle(2.0, 1.0, 0.5)
    hold = Hold(2.0, 1.0, radius=0.3, until=90.0)
    run(hold, robot, until=10.0)
    assert hold.status is Status.running
    assert math.hypot(robot.x - 2.0, robot.y - 1.0) < 0.01
    robot.x, robot.y = 3.0, 0.2  # pushed
    seen = run(hold, robot, until=60.0)
    back = next(o for o in seen if o.t > 12.0 and math.hypot(o.x - 2.0, o.y - 1.0) <= 0.15)
    assert back.t < 40.0
    assert math.hypot(robot.x - 2.0, robot.y - 1.0) <= 0.15
    assert hold.status is Status.running
    run(hold, robot, until=100.0)
    assert hold.status is Status.done
    assert robot.t == pytest.approx(90.0, abs=2 * CYCLE)


@pytest.mark.parametrize("lag", [1, 2])
def test_behaviours_cope_with_a_late_pose(lag: int) -> None:
    robot = Unicycle()
    go = GoTo(-2.0, 3.0, MotionOptions(speed=0.5), heading=0.0)
    run(go, robot, until=120.0, lag=lag)
    assert go.status is Status.done, go.reason
    assert math.hypot(robot.x + 2.0, robot.y - 3.0) <= go.motion.tolerance + 0.02
    route = FollowRoute([(-2.0, 6.0), (2.0, 6.0)], MotionOptions(speed=0.5), procedure="clothoid")
    run(route, robot, until=240.0, lag=lag)
    assert route.status is Status.done, route.reason
    assert math.hypot(robot.x - 2.0, robot.y - 6.0) <= 0.2


def test_clothoid_route_through_a_hairpin_and_short_legs() -> None:
    points = [(3.0, 0.0), (3.0, 0.6), (4.0, 0.6), (0.5, 1.0)]  # 90°, -90° on 0.6 m, then 174°
    robot = Unicycle()
    route = FollowRoute(points, MotionOptions(speed=0.4), procedure="clothoid")
    seen = run(route, robot, until=200.0)
    assert route.status is Status.done, route.reason
    assert math.hypot(robot.x - 0.5, robot.y - 1.0) <= 0.15
    path = np.array([(o.x, o.y) for o in seen])
    assert np.min(np.hypot(*(path - (4.0, 0.6)).T)) <= 0.15  # stopped at the hairpin


def finding(room: float | None) -> Callable[[Observation], float | None]:
    """An observation's look that finds `room`."""
    return lambda obs: room


def run_before(
    behaviour: Behaviour, robot: Unicycle, wall: Callable[[float], float | None], until: float
) -> list[Observation]:
    """`run` with an obstacle across the x axis at x = wall(t) (None: gone) that perception
    reports two cycles late, from its model of then: the observation's room."""
    seen = [robot.observe()]
    while behaviour.status is Status.running and robot.t < until:
        then = seen[max(len(seen) - 3, 0)]
        at = wall(then.t)
        free = None if at is None else wire.FreeDistance(t=then.t, distance=at - robot.x)
        room = None if free is None else ahead.room(free, ROBOT)
        robot.send(behaviour.step(dataclasses.replace(seen[-1], look=finding(room))))
        robot.step()
        seen.append(robot.observe())
    return seen


@pytest.mark.parametrize("procedure", ["straight", "clothoid"])
def test_a_route_stops_short_of_an_obstacle_ahead_and_goes_on_once_it_is_gone(
    procedure: str,
) -> None:
    """An obstacle 6 m ahead, known from 2 s on, gone at 40 s: the robot brakes, stands with
    its front STOP_MARGIN short of it (less a few cm for the latency), never closer, then
    drives on to the route's end."""
    robot = Unicycle()
    route = FollowRoute([(10.0, 0.0), (10.0, 2.0)], MotionOptions(speed=0.5), procedure)
    seen = run_before(route, robot, lambda t: 6.0 if 2.0 <= t < 40.0 else None, until=40.0)
    fronts = [o.x + FRONT for o in seen]
    assert max(fronts) <= 6.0 - ahead.STOP_MARGIN + 0.05
    assert max(fronts) >= 6.0 - ahead.STOP_MARGIN - 0.1  # and not much shorter
    assert route.status is Status.running and abs(seen[-1].v_s) < 0.02
    last = [o.v_s for o in seen if max(fronts) - (o.x + FRONT) < 0.2]
    assert max(last) < math.sqrt(2 * 0.3 * 0.2) + 0.02  # braking on the last 20 cm
    run_before(route, robot, lambda t: None, until=120.0)
    assert route.status is Status.done, route.reason
    assert math.hypot(robot.x - 10.0, robot.y - 2.0) <= 0.2


def test_an_obstacle_that_appears_close_stops_a_moving_robot() -> None:
    robot = Unicycle()
    go = GoTo(10.0, 0.0, MotionOptions(speed=0.5))
    run_before(go, robot, lambda t: None, until=6.0)
    assert robot.move.speed == pytest.approx(0.5)
    x = robot.x
    seen = run_before(go, robot, lambda t: x + FRONT + 0.6 if t >= 6.0 else None, until=12.0)
    assert "stop" in robot.sent
    assert max(o.x for o in seen) + FRONT < x + FRONT + 0.6  # stopped before touching it
    assert abs(seen[-1].v_s) < 0.02
