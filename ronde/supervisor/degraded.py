"""Whether the supervisor still hears perception (docs/runs.md §7): a perception event, or
a correction of the vehicle's estimate by perception (the determinant of its pose
covariance shrank between two poses), counts as hearing it. Odometry alone never shrinks
that determinant: its prediction is F P F^T + Q with a Jacobian F of determinant 1 (the
pose's x and y do not depend on the pose's own x and y, design.md §3.1) and Q positive
semidefinite, while a Kalman correction (I - K H) P always does.
A supervisor that has heard perception and then hears nothing of it for DEGRADED_AFTER s
of sim time is degraded: the robot runs on odometry, its estimate ever less sure, and the
supervisor widens the margins within which it counts a place as reached by
DEGRADED_MARGIN, until perception is heard again. A supervisor that never heard perception
(a robot flown without it) is not degraded: nothing was lost. Pure: sim time only.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

DEGRADED_AFTER = 10.0  # s of sim time without hearing perception
DEGRADED_MARGIN = 0.5  # m added to the arrival tolerance and the radius a place is held in
SHRINK = 1e-6  # the relative fall of the covariance's determinant that is a correction


def corrected(before: Sequence[Sequence[float]], after: Sequence[Sequence[float]]) -> bool:
    """Whether the estimate was corrected between two poses: the determinant of the pose
    covariance shrank (by more than rounding)."""
    return determinant(after) < determinant(before) * (1.0 - SHRINK)


def determinant(m: Sequence[Sequence[float]]) -> float:
    """det of a 3x3 matrix, by cofactors of its first row (in plain floats: np.linalg
    spends tens of microseconds checking and dispatching on a matrix this small)."""
    (a, b, c), (d, e, f), (g, h, i) = m
    return a * (e * i - f * h) + b * (f * g - d * i) + c * (d * h - e * g)


@dataclass
class PerceptionWatch:
    """When perception was last heard, and whether the supervisor is degraded."""

    heard: float | None = None  # sim time; None: never
    degraded: bool = False

    def hear(self, t: float) -> None:
        self.heard = t if self.heard is None else max(self.heard, t)

    def update(self, t: float) -> str | None:
        """At sim time t: "degraded" when it becomes so, "recovered" when perception is
        heard again, None when nothing changed."""
        if self.heard is None:
            return None
        silent = t - self.heard >= DEGRADED_AFTER
        if silent != self.degraded:
            self.degraded = silent
            return "degraded" if silent else "recovered"
        return None

    def due(self) -> float | None:
        """The sim time at which it becomes degraded unless perception is heard first."""
        if self.heard is None or self.degraded:
            return None
        return self.heard + DEGRADED_AFTER

    @property
    def margin(self) -> float:
        """Metres the arrival margins are widened by."""
        return DEGRADED_MARGIN if self.degraded else 0.0
