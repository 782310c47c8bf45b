"""The one angle wrap (docs/design.md §3): radians into [-pi, pi), for a number or an array."""

from __future__ import annotations

import math

import numpy as np
import pytest

from ronde.angles import wrap


@pytest.mark.parametrize(
    ("angle", "wrapped"),
    [
        (0.0, 0.0),
        (0.25, 0.25),
        (math.pi / 2, math.pi / 2),
        (3 * math.pi / 2, -math.pi / 2),
        (3.5, 3.5 - 2 * math.pi),
        (-7.0, -7.0 + 2 * math.pi),
        (20.0, 20.0 - 6 * math.pi),
    ],
)
def test_wrap(angle: float, wrapped: float) -> None:
    assert wrap(angle) == pytest.approx(wrapped)


def test_wrap_is_half_open() -> None:
    assert wrap(math.pi) == -math.pi
    assert wrap(-math.pi) == -math.pi


def test_wrap_takes_an_array_element_by_element() -> None:
    angles = np.array([0.25, math.pi, 3 * math.pi / 2, -7.0])
    assert wrap(angles) == pytest.approx([wrap(float(a)) for a in angles])
