"""Relocalization after a kidnap (§5, docs/design.md §3.7): the pose, near the estimate,
that best explains the recent sonar ranges against the map's expected surfaces.

The readings are the firings of the last ring turns, each with its sensor's pose relative
to the current estimate (the odometric steps between them hold wherever the robot was
carried). A hypothesis H of the current pose places every sensor at H composed with that
relative pose and predicts its range as the simulator's sonars hear (ronde.sim.sonar):
the nearest expected surface (wall piece, door the map says closed) whose perpendicular
from the sensor lies within the beam's half-angle of its axis and falls on the segment,
within the sonar's reach. A reading's cost is its squared residual over CAP squared, at
most 1 (an echo the map does not explain, a missed surface, an intruder cost 1 and no
more); a range heard where nothing is predicted costs 1, silence where a surface is
predicted costs 1. A hypothesis' score is its readings' mean cost, 0 (all explained) to
1.

The search scores a coarse grid of hypotheses (COARSE steps over +-SPAN m and +-TURN of
the estimate: wider than a robot is carried unseen for the 3 ring turns the kidnap watch
takes), then a fine grid (FINE steps) about the best coarse one. The best fine
hypothesis is accepted when:

- it explains the readings: score <= ACCEPT;
- it is clearly better than the estimate: at least GAIN below the estimate's score;
- it is unambiguous: every coarse hypothesis SEPARATE or more from it (in position or
  heading) scores at least AMBIGUITY above it, so no second place explains the readings
  nearly as well (a long plain corridor, a row of like offices).

Not accepted, the estimate is `refuted` when it too scores above ACCEPT or the best pose
scores GAIN below it (ambiguous, but clearly better): the readings say the robot is not
where it believes and no one pose near says where it is. An estimate that
explains the readings (a robot in a stretch its sonars hear little of, or one the
corrections had drifted from and would bring back) is not refuted.

The pose found is the mean of the fine hypotheses that score within one reading's cost of
the best (specular ranges fix the heading only to which sensors hear what, so the best
is a plateau more than a peak), its covariance their spread about it plus one fine step
(position, heading) squared: what the search knows. The corrections of walls and
beacons refine it from there.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from ronde.angles import wrap
from ronde.perception.echoes import Surface, sensor_pose
from ronde.robot import RobotConfig

CAP = 0.25  # m: a residual this large or more costs as much as an unexplained reading
SPAN = 2.0  # m each way in x and y
TURN = math.radians(45.0)  # each way in heading
COARSE = (0.2, math.radians(7.5))  # m, rad
FINE = (0.04, math.radians(1.5))  # m, rad, over +-1 coarse step
ACCEPT = 0.3  # the score a hypothesis needs to explain the readings
GAIN = 0.2  # how much better than the estimate's score it must be
SEPARATE = (0.5, math.radians(10.0))  # m, rad: a hypothesis this far is a second place
AMBIGUITY = 0.05  # how much worse every second place must score: one reading in twenty
CHUNK = 256  # hypotheses scored at once


@dataclass(frozen=True)
class Firing:
    """One firing of the ring: the sensor's pose relative to the current estimate (in the
    estimate's frame), and the range heard (None: nothing within reach)."""

    x: float
    y: float
    theta: float
    range: float | None


@dataclass(frozen=True)
class Found:
    """What the search found: the best pose, its score, the estimate's, the best second
    place's, and whether it is accepted (else `why` not)."""

    pose: tuple[float, float, float]
    covariance: np.ndarray
    score: float
    estimate_score: float
    second_score: float
    accepted: bool
    why: str

    @property
    def refuted(self) -> bool:
        """Whether the readings refute the estimate: it explains too little of them, or a
        pose near explains clearly more."""
        return self.estimate_score > ACCEPT or self.estimate_score - self.score >= GAIN


def relative(
    X_now: Sequence[float], sensor: tuple[float, float, float]
) -> tuple[float, float, float]:
    """A sensor's pose (in the building's frame, from the estimates) in the frame of the
    estimate X_now."""
    sx, sy, st = sensor
    x, y, theta = X_now
    c, s = math.cos(theta), math.sin(theta)
    dx, dy = sx - x, sy - y
    return c * dx + s * dy, -s * dx + c * dy, wrap(st - theta)


def firing(
    X_now: Sequence[float],
    X_firing: Sequence[float],
    sensor: int,
    range_: float | None,
    robot: RobotConfig,
) -> Firing:
    """A firing of `sensor` from the robot at X_firing, relative to the estimate X_now."""
    x, y, theta = X_firing
    return Firing(*relative(X_now, sensor_pose((x, y, theta), robot.sonars[sensor])), range_)


class Scorer:
    """Scores hypotheses of the current pose against the expected surfaces."""

    def __init__(self, surfaces: Sequence[Surface], robot: RobotConfig) -> None:
        a = np.array([s.a for s in surfaces], dtype=float).reshape(-1, 2)
        b = np.array([s.b for s in surfaces], dtype=float).reshape(-1, 2)
        length = np.hypot(*(b - a).T)
        self.a = a
        self.u = (b - a) / length[:, None]
        self.length = length
        self.min_cos = math.cos(robot.sonar_half_angle)
        self.reach = robot.sonar_max_range

    def predicted(self, sx: np.ndarray, sy: np.ndarray, st: np.ndarray) -> np.ndarray:
        """The specular range each sensor pose (any shape) hears, inf where none."""
        dx = sx[..., None] - self.a[:, 0]
        dy = sy[..., None] - self.a[:, 1]
        ux, uy = self.u[:, 0], self.u[:, 1]
        d = dx * -uy + dy * ux  # signed distance to the line, normal (-uy, ux)
        distance = np.abs(d)
        sign = np.sign(d)
        towards = (uy * sign) * np.cos(st)[..., None] + (-ux * sign) * np.sin(st)[..., None]
        along = dx * ux + dy * uy
        heard = (
            (distance > 0.0)
            & (distance <= self.reach)
            & (towards >= self.min_cos)
            & (along >= 0.0)
            & (along <= self.length)
        )
        return np.where(heard, distance, np.inf).min(axis=-1)

    def scores(self, hypotheses: np.ndarray, firings: Sequence[Firing]) -> np.ndarray:
        """The mean cost of the firings from each hypothesis (N x 3), in [0, 1]."""
        fx = np.array([f.x for f in firings])
        fy = np.array([f.y for f in firings])
        ft = np.array([f.theta for f in firings])
        measured = np.array([np.inf if f.range is None else f.range for f in firings])
        out = np.empty(len(hypotheses))
        for start in range(0, len(hypotheses), CHUNK):
            H = hypotheses[start : start + CHUNK]
            c, s = np.cos(H[:, 2:3]), np.sin(H[:, 2:3])
            sx = H[:, 0:1] + c * fx - s * fy
            sy = H[:, 1:2] + s * fx + c * fy
            predicted = self.predicted(sx, sy, H[:, 2:3] + ft)
            both = np.isfinite(predicted) & np.isfinite(measured)
            neither = ~np.isfinite(predicted) & ~np.isfinite(measured)
            residual = np.where(both, predicted, 0.0) - np.where(both, measured, 0.0)
            cost = np.where(both, np.minimum((residual / CAP) ** 2, 1.0), 1.0)
            out[start : start + CHUNK] = np.where(neither, 0.0, cost).mean(axis=1)
        return out


def grid(
    centre: Sequence[float], span: float, turn: float, steps: tuple[float, float]
) -> np.ndarray:
    """Hypotheses every `steps` (m, rad) within +-span and +-turn of `centre`."""
    n, m = round(span / steps[0]), round(turn / steps[1])
    offsets = np.arange(-n, n + 1) * steps[0]
    turns = np.arange(-m, m + 1) * steps[1]
    dx, dy, dth = np.meshgrid(offsets, offsets, turns, indexing="ij")
    x, y, theta = centre
    return np.column_stack([x + dx.ravel(), y + dy.ravel(), theta + dth.ravel()])


def search(estimate: Sequence[float], firings: Sequence[Firing], scorer: Scorer) -> Found:
    """The pose near `estimate` that best explains the firings, and whether it is
    accepted (see the module's criterion)."""
    X = np.asarray(estimate, dtype=float)
    estimate_score = float(scorer.scores(X[None, :], firings)[0])
    coarse = grid(X, SPAN, TURN, COARSE)
    coarse_scores = scorer.scores(coarse, firings)
    start = coarse[int(np.argmin(coarse_scores))]
    fine = grid(start, COARSE[0], COARSE[1], FINE)
    fine_scores = scorer.scores(fine, firings)
    k = int(np.argmin(fine_scores))
    score = float(fine_scores[k])
    near = fine[fine_scores <= score + 1.0 / len(firings)]  # within one reading of the best
    offsets = near - fine[k]
    offsets[:, 2] = wrap(offsets[:, 2])
    best = fine[k] + offsets.mean(axis=0)
    spread = offsets - offsets.mean(axis=0)
    covariance = spread.T @ spread / len(near) + np.diag([FINE[0] ** 2, FINE[0] ** 2, FINE[1] ** 2])
    apart = (np.hypot(*(coarse[:, :2] - best[:2]).T) >= SEPARATE[0]) | (
        np.abs(wrap(coarse[:, 2] - best[2])) >= SEPARATE[1]
    )
    second = float(coarse_scores[apart].min()) if apart.any() else 1.0
    if score > ACCEPT:
        why = f"the best pose explains too little (score {score:.2f} > {ACCEPT})"
    elif estimate_score - score < GAIN:
        why = f"no clearly better pose (score {score:.2f}, the estimate's {estimate_score:.2f})"
    elif second - score < AMBIGUITY:
        why = f"ambiguous: a pose {SEPARATE[0]} m or more away scores {second:.2f}"
    else:
        why = ""
    pose = (float(best[0]), float(best[1]), float(wrap(best[2])))
    return Found(pose, covariance, score, estimate_score, second, not why, why)
