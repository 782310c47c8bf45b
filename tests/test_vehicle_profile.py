"""One axis of the inner control loop (§4.3): HOLD / ACCEL / DECCEL / MOVE."""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass, field

import pytest

from ronde.vehicle.profile import ACCEL, DECCEL, HOLD, MOVE, Profile

CYCLE = 0.08
TOLERANCE = 0.002


@dataclass
class Axis:
    """A perfect one-axis drive: it follows each order within an acceleration limit."""

    profile: Profile
    limit: float = 2.0
    position: float = 0.0
    speed: float = 0.0
    states: list[str] = field(default_factory=list)
    orders: list[float] = field(default_factory=list)
    positions: list[float] = field(default_factory=list)

    def cycle(self, disturbance: float = 0.0) -> None:
        start = self.position
        step = self.limit * CYCLE
        previous = self.speed
        self.speed += min(max(self.profile.order - self.speed, -step), step)
        self.position += (previous + self.speed) / 2 * CYCLE + disturbance
        self.positions.append(self.position)
        ds = self.position - start
        self.orders.append(self.profile.step(ds, ds / CYCLE))
        self.states.append(self.profile.state)

    def run(self, cycles: int) -> None:
        for _ in range(cycles):
            self.cycle()

    def phases(self) -> list[str]:
        """The states visited, each once per visit."""
        return [s for i, s in enumerate(self.states) if i == 0 or self.states[i - 1] != s]


def axis(speed: float = 0.3, accel: float = 0.3) -> Axis:
    return Axis(Profile(CYCLE, TOLERANCE, speed, accel))


def test_starts_holding_still() -> None:
    drive = axis()
    drive.run(10)
    assert drive.phases() == [HOLD]
    assert drive.orders == [0.0] * 10


def test_a_long_move_goes_through_every_state_and_stops_at_d() -> None:
    drive = axis()
    drive.profile.command(2.0, 0.3, 0.3)
    assert drive.profile.state == ACCEL
    drive.run(150)
    assert drive.phases() == [ACCEL, MOVE, DECCEL, HOLD]
    assert drive.position == pytest.approx(2.0, abs=TOLERANCE)
    assert max(drive.orders) == pytest.approx(0.3)
    assert drive.profile.target == 2.0


def test_deceleration_begins_within_the_braking_distance() -> None:
    drive = axis(speed=0.5, accel=0.4)
    drive.profile.command(3.0, 0.5, 0.4)
    while drive.profile.state != DECCEL:
        drive.cycle()
    remaining = 3.0 - drive.profile.s
    braking = 0.5**2 / (2 * 0.4)
    assert braking <= remaining <= braking + 0.5 / drive.profile.gain + 0.5 * CYCLE


def test_the_order_respects_speed_and_acceleration() -> None:
    drive = axis(speed=0.6, accel=0.5)
    drive.profile.command(3.0, 0.6, 0.5)
    drive.run(40)
    drive.profile.command(-1.0, 0.6, 0.5)  # reverse mid-move
    drive.run(40)
    drive.profile.stop()
    drive.run(60)
    orders = [0.0, *drive.orders]
    assert max(abs(o) for o in orders) <= 0.6 + 1e-12
    assert max(abs(b - a) for a, b in itertools.pairwise(orders)) <= 0.5 * CYCLE + 1e-12


def test_a_short_move_never_reaches_move() -> None:
    drive = axis()
    drive.profile.command(0.1, 0.3, 0.3)
    drive.run(60)
    assert drive.phases() == [ACCEL, DECCEL, HOLD]
    assert max(drive.orders) < 0.3
    assert drive.position == pytest.approx(0.1, abs=TOLERANCE)


def test_a_negative_move_goes_backwards() -> None:
    drive = axis()
    drive.profile.command(-1.5, 0.3, 0.3)
    drive.run(120)
    assert drive.phases() == [ACCEL, MOVE, DECCEL, HOLD]
    assert min(drive.orders) == pytest.approx(-0.3)
    assert max(drive.orders) <= 0.0
    assert drive.position == pytest.approx(-1.5, abs=TOLERANCE)


def test_landing_does_not_overshoot() -> None:
    drive = axis(speed=1.0, accel=1.0)
    drive.profile.command(2.0, 1.0, 1.0)
    drive.run(120)
    assert drive.position == pytest.approx(2.0, abs=TOLERANCE)
    assert max(drive.positions) <= 2.0 + TOLERANCE
    assert all(order >= 0.0 for order in drive.orders)


def test_a_rotation_axis_in_radians() -> None:
    drive = Axis(Profile(CYCLE, math.radians(0.2), math.radians(45), math.radians(45)), limit=6.0)
    drive.profile.command(math.radians(-90), math.radians(45), math.radians(45))
    drive.run(80)
    assert drive.phases() == [ACCEL, MOVE, DECCEL, HOLD]
    assert drive.position == pytest.approx(math.radians(-90), abs=math.radians(0.2))


def test_a_zero_move_holds() -> None:
    drive = axis()
    drive.profile.command(0.0, 0.3, 0.3)
    assert drive.profile.state == HOLD
    drive.run(5)
    assert drive.orders == [0.0] * 5


def test_stop_mid_move_brakes_at_a_and_holds_where_it_rests() -> None:
    drive = axis(speed=0.5, accel=0.5)
    drive.profile.command(5.0, 0.5, 0.5)
    while drive.profile.state != MOVE:
        drive.cycle()
    drive.run(5)
    drive.profile.stop()
    assert drive.profile.state == DECCEL
    assert drive.profile.s == 0.0
    at_stop = drive.position
    drive.states.clear()
    drive.run(60)
    assert drive.phases() == [DECCEL, HOLD]
    travelled = drive.position - at_stop
    braking = 0.5**2 / (2 * 0.5)
    # one cycle passes at full speed before the first reduced order reaches the wheels
    assert braking <= travelled <= braking + 0.5 * CYCLE + 0.005
    assert drive.profile.target == pytest.approx(drive.profile.s, abs=1e-3)


def test_stop_does_not_drive_back() -> None:
    drive = axis(speed=0.5, accel=0.5)
    drive.profile.command(5.0, 0.5, 0.5)
    drive.run(30)
    drive.profile.stop()
    drive.positions.clear()
    drive.run(60)
    assert drive.positions[-1] >= max(drive.positions) - 1e-3
    assert drive.speed == pytest.approx(0.0, abs=1e-3)


def test_stop_while_holding_keeps_holding() -> None:
    drive = axis()
    drive.profile.stop()
    assert drive.profile.state == DECCEL
    drive.run(5)
    assert drive.phases() == [HOLD]
    assert drive.position == 0.0


def test_hold_servoes_a_disturbance_back() -> None:
    drive = axis()
    drive.profile.command(0.5, 0.3, 0.3)
    drive.run(60)
    assert drive.profile.state == HOLD
    drive.cycle(disturbance=0.05)  # pushed 5 cm forward
    drive.run(40)
    assert drive.profile.state == HOLD
    assert drive.position == pytest.approx(0.5, abs=TOLERANCE)
    assert min(drive.orders) < 0.0  # it drove back


def test_a_repeated_command_resets_the_accumulated_displacement() -> None:
    drive = axis()
    drive.profile.command(1.0, 0.3, 0.3)
    drive.run(30)
    assert drive.profile.state == MOVE
    drive.profile.command(1.0, 0.3, 0.3)
    assert drive.profile.s == 0.0
    drive.cycle()
    assert drive.profile.state == MOVE
    at_renewal = drive.position - drive.profile.s
    drive.run(80)
    assert drive.position == pytest.approx(at_renewal + 1.0, abs=TOLERANCE)


def test_braking_speed_stops_exactly_after_the_remaining_distance() -> None:
    profile = Profile(CYCLE, TOLERANCE, 0.3, 0.3)
    assert profile.braking_speed(0.0) == 0.0
    assert profile.braking_speed(-1.0) == 0.0
    for v in (0.01, 0.3, 1.0):  # braking distance v^2 / 2a, plus v / g for the servo's tail
        assert profile.braking_speed(v**2 / (2 * 0.3) + v / profile.gain) == pytest.approx(v)
    near = profile.braking_speed(1e-6)
    assert near == pytest.approx(profile.gain * 1e-6, rel=1e-3)
