"""The clothoid pair of §4.9, checked by integrating its curvature numerically."""

from __future__ import annotations

import math

import numpy as np
import pytest

from ronde.supervisor.clothoid import ClothoidTurn, clothoid_turn, sharpness_for

CASES = [  # deflection (rad), sharpness (rad/m^2), max curvature (rad/m)
    (math.pi / 2, 3.0, 10.0),  # two clothoids meeting
    (math.pi / 2, math.pi, 1.0),  # clothoid, arc, clothoid
    (-math.radians(30.0), 1.0, 5.0),
    (-math.radians(135.0), 2.0, 0.8),
    (math.radians(170.0), 0.5, 2.0),
    (math.radians(3.0), 8.0, 1.0),
]


def cumulative(values: np.ndarray, s: np.ndarray) -> np.ndarray:
    """The running integral of samples over s by trapezoids, 0 at s[0]."""
    return np.concatenate([[0.0], np.cumsum((values[1:] + values[:-1]) / 2 * np.diff(s))])


def integrate(turn: ClothoidTurn, samples: int = 20000) -> dict[str, np.ndarray]:
    """Heading and position along the turn from its curvature alone, starting at the
    origin heading along +x (midpoint rule for the heading, trapezoids for x and y)."""
    s = np.linspace(0.0, turn.length, samples + 1)
    middles = turn.curvature((s[1:] + s[:-1]) / 2)
    theta = np.concatenate([[0.0], np.cumsum(middles * np.diff(s))])
    return {
        "s": s,
        "c": turn.curvature(s),
        "theta": theta,
        "x": cumulative(np.cos(theta), s),
        "y": cumulative(np.sin(theta), s),
    }


@pytest.mark.parametrize(("deflection", "sharpness", "max_curvature"), CASES)
def test_the_turn_deflects_by_the_angle_and_ends_on_the_outgoing_leg(
    deflection: float, sharpness: float, max_curvature: float
) -> None:
    turn = clothoid_turn(deflection, sharpness, max_curvature)
    curve = integrate(turn)
    assert curve["theta"][-1] == pytest.approx(deflection, abs=1e-7)
    # The incoming leg is the -x axis up to the corner at (T, 0); the outgoing leg leaves
    # the corner at angle `deflection`: the turn must end on it, T from the corner.
    t = turn.tangent_length
    end = (curve["x"][-1], curve["y"][-1])
    assert end[0] == pytest.approx(t + t * math.cos(deflection), abs=1e-6)
    assert end[1] == pytest.approx(t * math.sin(deflection), abs=1e-6)
    assert turn.heading(turn.length) == pytest.approx(deflection)
    assert turn.curvature(-0.1) == 0.0 and turn.curvature(turn.length + 0.1) == 0.0


@pytest.mark.parametrize(("deflection", "sharpness", "max_curvature"), CASES)
def test_curvature_is_continuous_and_linear_in_arc_length(
    deflection: float, sharpness: float, max_curvature: float
) -> None:
    turn = clothoid_turn(deflection, sharpness, max_curvature)
    curve = integrate(turn)
    c, h = curve["c"], turn.length / (len(curve["s"]) - 1)
    sign = math.copysign(1.0, deflection)
    assert c[0] == 0.0 and c[-1] == pytest.approx(0.0, abs=1e-12)  # tangent to both legs
    assert np.max(np.abs(np.diff(c))) <= sharpness * h * (1 + 1e-9)  # no jump anywhere
    kinks = np.abs(np.diff(c, 2)) > 1e-9
    assert np.count_nonzero(kinks) <= 4  # straight pieces, bent only where phases meet
    rising = curve["s"] <= turn.spiral_length
    assert c[rising] == pytest.approx(sign * sharpness * curve["s"][rising])  # C(s) = k s
    assert np.max(np.abs(c)) == pytest.approx(turn.peak_curvature)
    assert turn.peak_curvature <= max_curvature + 1e-12


@pytest.mark.parametrize(("deflection", "sharpness", "max_curvature"), CASES)
def test_heading_is_the_integral_of_curvature(
    deflection: float, sharpness: float, max_curvature: float
) -> None:
    turn = clothoid_turn(deflection, sharpness, max_curvature)
    curve = integrate(turn)
    assert turn.heading(curve["s"]) == pytest.approx(curve["theta"], abs=1e-7)


@pytest.mark.parametrize(("deflection", "sharpness", "max_curvature"), CASES)
def test_sampled_points_follow_the_integrated_curve(
    deflection: float, sharpness: float, max_curvature: float
) -> None:
    turn = clothoid_turn(deflection, sharpness, max_curvature)
    curve = integrate(turn)
    points = turn.points(40)
    assert points.shape == (41, 2)
    assert points[0].tolist() == [0.0, 0.0]
    every = (len(curve["s"]) - 1) // 40  # the integrated samples at the same arc lengths
    assert points[:, 0] == pytest.approx(curve["x"][::every], abs=1e-5)  # Simpson on 40 panels
    assert points[:, 1] == pytest.approx(curve["y"][::every], abs=1e-5)
    t = turn.tangent_length  # the end lies on the outgoing leg, T from the corner at (T, 0)
    assert points[-1, 0] == pytest.approx(t + t * math.cos(deflection), abs=1e-5)
    assert points[-1, 1] == pytest.approx(t * math.sin(deflection), abs=1e-5)


def test_a_turn_of_nothing_samples_to_its_start() -> None:
    assert clothoid_turn(0.0, 1.0, 1.0).points(4).tolist() == [[0.0, 0.0]] * 5


def test_an_arc_appears_only_when_the_clothoids_would_be_too_sharp() -> None:
    free = clothoid_turn(math.pi / 2, 2.0, 10.0)
    assert free.arc_length == 0.0
    assert free.peak_curvature == pytest.approx(math.sqrt(2.0 * math.pi / 2))
    capped = clothoid_turn(math.pi / 2, 2.0, 1.0)
    assert capped.peak_curvature == 1.0
    assert capped.spiral_length == pytest.approx(0.5)
    assert capped.arc_length == pytest.approx(math.pi / 2 - 0.5)


def test_driven_at_constant_speed_the_turn_is_one_trapezoid_of_angular_speed() -> None:
    """§4.9: with k = a / v_s^2 the turn's ACCEL, MOVE and DECCEL phases draw the curve."""
    speed, accel = 0.5, math.radians(45.0)
    turn = clothoid_turn(math.pi / 2, sharpness_for(accel, speed), 1.0)
    assert turn.angular_accel(speed) == pytest.approx(accel)
    top = turn.angular_speed(speed)
    t = np.linspace(0.0, turn.length / speed, 5001)
    ramp = top / accel  # seconds of ACCEL, and of DECCEL
    omega = np.minimum(np.minimum(accel * t, accel * (t[-1] - t)), top)
    assert ramp * speed == pytest.approx(turn.spiral_length)
    assert omega / speed == pytest.approx(turn.curvature(speed * t), abs=1e-9)


def test_a_scaled_turn_is_the_turn_of_the_scaled_parameters() -> None:
    turn = clothoid_turn(math.radians(100.0), 3.0, 1.5)
    half = turn.scaled(0.5)
    fresh = clothoid_turn(math.radians(100.0), 3.0 * 4, 1.5 * 2)
    for field in ("sharpness", "peak_curvature", "spiral_length", "arc_length", "tangent_length"):
        assert getattr(half, field) == pytest.approx(getattr(fresh, field))


def test_no_deflection_is_no_turn() -> None:
    turn = clothoid_turn(0.0, 1.0, 1.0)
    assert (turn.length, turn.tangent_length, turn.peak_curvature) == (0.0, 0.0, 0.0)


@pytest.mark.parametrize(
    ("deflection", "sharpness", "max_curvature", "message"),
    [
        (math.pi, 1.0, 1.0, "less than pi"),
        (-4.0, 1.0, 1.0, "less than pi"),
        (1.0, 0.0, 1.0, "sharpness"),
        (1.0, 1.0, -1.0, "max_curvature"),
        (1.0, math.nan, 1.0, "sharpness"),
    ],
)
def test_impossible_turns_are_refused(
    deflection: float, sharpness: float, max_curvature: float, message: str
) -> None:
    with pytest.raises(ValueError, match=message):
        clothoid_turn(deflection, sharpness, max_curvature)


def test_sharpness_from_turn_acceleration_and_speed() -> None:
    assert sharpness_for(0.8, 0.4) == pytest.approx(5.0)  # k = a / v_s^2
