"""The writers of the text protocol (§4.2): what each writes parses back to the same values,
within the parser's limits and at the writer's precision."""

from __future__ import annotations

import math
import random

import numpy as np
import pytest

from ronde.vehicle import protocol
from ronde.vehicle.protocol import (
    DECIMALS,
    MAX_LENGTH,
    MIN_RATE,
    MOVE_LIMITS,
    TURN_LIMITS,
    CorrectPos,
    Move,
    ResetPos,
    Stop,
    Turn,
    correct_pos,
    move,
    parse,
    reset_pos,
    stop,
    turn,
)

SEEDS = range(5)


def _clipped(value: float, low: float, high: float) -> float:
    return round(min(max(value, low), high), DECIMALS)


def test_commands_stay_within_the_protocol_limits() -> None:
    assert move(2.5, 0.5, 0.3) == "m 2.500, 0.500, 0.300"
    assert move(-250.0, 0.5, 0.3) == "m -100.000, 0.500, 0.300"
    assert turn(-90.0, 45.0, 45.0) == "t -90.000, 45.000, 45.000"
    assert turn(10.0, 500.0, 1e-9) == "t 10.000, 180.000, 0.001"
    assert parse(move(1e6, 9.0, 9.0)) == Move(d=100.0, speed=1.5, accel=2.0)
    assert parse(turn(-1e6, 0.0, 1e3)) == Turn(d=-3600.0, speed=MIN_RATE, accel=360.0)


@pytest.mark.parametrize("seed", SEEDS)
def test_moves_and_turns_parse_back_to_their_values_rounded(seed: int) -> None:
    rng = random.Random(seed)
    for _ in range(200):
        for write, kind, limits in ((move, Move, MOVE_LIMITS), (turn, Turn, TURN_LIMITS)):
            d = rng.uniform(-1.2, 1.2) * limits.d
            v = rng.uniform(-0.1, 1.2) * limits.speed
            a = rng.uniform(-0.1, 1.2) * limits.accel
            assert parse(write(d, v, a)) == kind(
                d=_clipped(d, -limits.d, limits.d),
                speed=_clipped(v, MIN_RATE, limits.speed),
                accel=_clipped(a, MIN_RATE, limits.accel),
            )


@pytest.mark.parametrize("limits", [MOVE_LIMITS, TURN_LIMITS])
def test_the_limits_themselves_are_written_and_taken(limits: protocol.Limits) -> None:
    write = move if limits is MOVE_LIMITS else turn
    for d in (-limits.d, limits.d):
        command = parse(write(d, limits.speed, limits.accel))
        assert (command.d, command.speed, command.accel) == (d, limits.speed, limits.accel)
    command = parse(write(0.0, MIN_RATE, MIN_RATE))
    assert (command.speed, command.accel) == (MIN_RATE, MIN_RATE)


@pytest.mark.parametrize(
    ("values", "message"),
    [
        ((math.nan, 0.3, 0.3), "m: parameter d = nan: expected a finite number"),
        ((1.0, math.inf, 0.3), "m: parameter v = inf"),
        ((1.0, 0.3, -math.inf), "m: parameter a = -inf"),
    ],
)
def test_a_move_that_is_not_finite_is_refused(
    values: tuple[float, float, float], message: str
) -> None:
    with pytest.raises(ValueError, match=message):
        move(*values)


def test_stop_parses_back() -> None:
    assert parse(stop()) == Stop()


@pytest.mark.parametrize("seed", SEEDS)
def test_reset_pos_parses_back_exactly(seed: int) -> None:
    rng = np.random.default_rng(seed)
    pose = tuple(float(v) for v in rng.normal(0.0, 100.0, 3))
    root = rng.normal(0.0, 1.0, (3, 3))
    cov = root @ root.T + 1e-3 * np.eye(3)
    cov = (cov + cov.T) / 2
    assert parse(reset_pos(pose)) == ResetPos(pose=pose)
    command = parse(reset_pos(pose, cov.tolist()))
    assert command == ResetPos(pose=pose, covariance=tuple(map(tuple, cov.tolist())))


@pytest.mark.parametrize(
    ("pose", "cov", "message"),
    [
        ((0.0, math.nan, 0.0), None, "ResetPos: parameter X holds nan"),
        ((0.0, 0.0), None, "ResetPos: parameter X has 2 numbers: expected 3"),
        ((0.0, 0.0, 0.0), [[1, 0, 0], [0, 1, 0], [0, 0, -1]], "C must be positive definite"),
        ((0.0, 0.0, 0.0), [[1, 0.5, 0], [0, 1, 0], [0, 0, 1]], "C must be symmetric"),
        ((0.0, 0.0, 0.0), [[1, 0], [0, 1]], "ResetPos: parameter C has 2 rows"),
    ],
)
def test_reset_pos_refuses_what_the_vehicle_would(
    pose: tuple[float, ...], cov: list[list[float]] | None, message: str
) -> None:
    with pytest.raises(ValueError, match=message):
        reset_pos(pose, cov)


def test_a_correction_that_fits_is_written_exactly() -> None:
    Y, K = [0.5, 0.25, 0.0], [[0.5, 0.0, 0.0], [0.0, 0.5, 0.0], [0.0, 0.0, 0.5]]
    text = correct_pos(Y, K)
    assert text == "CorrectPos [0.5,0.25,0.0],[[0.5,0.0,0.0],[0.0,0.5,0.0],[0.0,0.0,0.5]]"
    assert parse(text) == CorrectPos(innovation=tuple(Y), gain=tuple(map(tuple, K)))


@pytest.mark.parametrize("seed", SEEDS)
def test_a_correction_at_full_precision_parses_back_exactly(seed: int) -> None:
    rng = np.random.default_rng(seed)
    Y, K = rng.normal(0.0, 0.1, 3), rng.normal(0.0, 0.5, (3, 3))
    text = correct_pos(Y.tolist(), K.tolist())
    assert len(text) <= MAX_LENGTH
    command = parse(text)
    assert isinstance(command, CorrectPos)
    assert np.array_equal(command.innovation, Y) and np.array_equal(command.gain, K)


def test_the_longest_correction_fits_and_parses_back_exactly() -> None:
    """Twelve floats whose repr is as long as a float's can be (24 characters) still fit
    in MAX_LENGTH."""
    longest = -1.2345678901234567e-100
    assert len(repr(longest)) == 24
    Y, K = [longest] * 3, [[longest] * 3] * 3
    text = correct_pos(Y, K)
    assert len(text) <= MAX_LENGTH
    assert parse(text) == CorrectPos(innovation=tuple(Y), gain=tuple(map(tuple, K)))


def test_a_correction_that_is_not_finite_is_refused() -> None:
    with pytest.raises(ValueError, match="CorrectPos: parameter K holds inf"):
        correct_pos([0.0, 0.0, 0.0], [[math.inf, 0, 0], [0, 1, 0], [0, 0, 1]])
