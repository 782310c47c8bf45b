"""The composite local model (§2.4, §3.4-3.8, docs/design.md §3.6): the segments the sonars hear
around the robot, each with a unique id, line parameters (rho, alpha) about a point near
it with their covariance, an extent, and an integer confidence 0..5.

The model lives in the building's frame, placed from the pose estimates, so what matters
when a new reading is matched to it is the error of the estimate *now* relative to the
estimates it was built from. Prediction (§3.5) therefore carries the model along with the
vehicle's motion: a static world, whose segments take a small process noise per second
and, through J = d (rho, alpha) / d (rigid motion about the robot), the covariance the
estimate's error gained since the last prediction (odometry's growth, and the changes of
the estimate that corrections made). A correction moves the estimate itself, and the model
moves with it (`move`): left where the uncorrected estimate placed it, it would stand off
the readings placed from the corrected one by the whole correction.

Each reading (ronde.perception.readings) is a partial observation of a segment (§3.3,
principle 3): the range to a line n . (p - c) = rho from a sensor at s is
h = rho - n . (s - c), with H = [1, -t . (s - c)]. It is matched (§3.6) to the segment
nearest in squared Mahalanobis distance nu^2 / (H C H^T + sigma_r^2) within the 1-D
chi-square gate, among the segments whose normal lies in its beam and whose extent,
lengthened by EXTEND, holds its foot; the match updates that segment by the Kalman
equations (§3.7, eqs. 5-7) and lengthens its extent to the foot. A reading that matches
nothing waits in a pool; two pooled readings of one surface (the same sensor as the robot
moves, or sensors side by side), fitted by ronde.perception.segments and coherent, become
a new segment with a large covariance (§3.8).

The model's cycle is one turn of the sonar ring, in which every sensor fires once. At the
end of each (§3.8, docs/design.md §3.6): every segment's confidence drops by 1, those matched during
the cycle gain 2 (at most 5), those at 0 are removed, and those created during the cycle
start at 1. Segments wholly further than FOCUS from the robot are forgotten; two segments
whose lines agree within the 2-D gate and whose extents meet are fused into the older.
"""

from __future__ import annotations

import itertools
import math
from collections import deque
from dataclasses import dataclass, field
from typing import NamedTuple

import numpy as np

from ronde.angles import wrap
from ronde.perception import segments, small
from ronde.perception.lines import Line, Segment, difference, rigid_covariance
from ronde.perception.readings import Reading, again
from ronde.perception.window import PoseWindow
from ronde.robot import RobotConfig

MAX_CONFIDENCE = 5
GATE_1D = 6.63  # chi-square, 1 degree of freedom, 99 %
GATE_2D = 9.21  # chi-square, 2 degrees of freedom, 99 %
SIGMAS = 3.0
EXTEND = 1.0  # m beyond a segment's ends that a reading's foot may lengthen it
REANCHOR = 0.5  # m: a segment's reference point follows its midpoint once this far off
STATIC_NOISE = np.diag([0.001**2, math.radians(0.05) ** 2])  # per second, static world
NEW_COVARIANCE = np.diag([0.05**2, math.radians(5.0) ** 2])  # added to a new segment's (§3.8)
POOL_TIME = 3.0  # s an unmatched reading waits for a partner
PAIR_GAP = 1.2  # m at most between the feet of two readings paired into a segment
FOCUS = 6.0  # m: segments wholly further from the robot are forgotten
SUPPORT = 16  # readings a segment remembers where they fell
MOVES_KEPT = 64  # motions of the model a segment keeps before it carries its readings' feet
FIT_SLACK = math.radians(2.0)  # heading error allowed a pair's normal beyond their beams


class Support(NamedTuple):
    """Where a reading fell on a segment (a named tuple: the model moves thousands)."""

    t: float
    foot: tuple[float, float]
    sensor: int


class Motion(NamedTuple):
    """A rigid motion of the model: turned by dtheta about `pivot`, which goes to `to`."""

    pivot: np.ndarray
    to: np.ndarray
    dtheta: float
    turn: tuple[float, float]  # cos and sin of dtheta
    between: tuple[tuple[float, float], tuple[float, float]]  # pivot and to, as floats

    @classmethod
    def of(cls, pivot: np.ndarray, to: np.ndarray, dtheta: float) -> Motion:
        (px, py), (tx, ty) = pivot.tolist(), to.tolist()
        return cls(pivot, to, dtheta, (math.cos(dtheta), math.sin(dtheta)), ((px, py), (tx, ty)))

    def carry(self, foot: tuple[float, float]) -> tuple[float, float]:
        """Where a reading fell, moved along."""
        ((px, py), (tx, ty)), (c, s) = self.between, self.turn
        dx, dy = foot[0] - px, foot[1] - py
        return tx + c * dx - s * dy, ty + s * dx + c * dy


@dataclass
class Primitive:
    """One segment of the model."""

    id: int
    line: Line
    s0: float
    s1: float
    confidence: int = 1
    new: bool = True  # created during this cycle
    matched: bool = False  # during this cycle
    explained: str | None = None  # the map surface that explains it, if any
    waiting: list[Reading] = field(default_factory=list)  # readings not yet used elsewhere
    _feet: deque[tuple[Support, int]] = field(
        default_factory=lambda: deque(maxlen=SUPPORT), repr=False
    )  # each with how many of _moves it was already carried by
    _moves: list[Motion] = field(default_factory=list, repr=False)  # since the last carried out

    @property
    def segment(self) -> Segment:
        return Segment(self.line, self.s0, self.s1)

    def move(self, motion: Motion) -> None:
        """The segment carried by a rigid motion: its line at once, where its readings fell
        when next read (`support`)."""
        self.line = self.line.moved(motion.pivot, motion.to, motion.dtheta)
        self._moves.append(motion)

    def add_support(self, u: Support) -> None:
        """Where a reading fell, as the model stands: carried by the motions after it alone."""
        if len(self._moves) >= MOVES_KEPT:
            self._carry_out()
        self._feet.append((u, len(self._moves)))

    @property
    def support(self) -> tuple[Support, ...]:
        """Where its last SUPPORT readings fell, each carried by every motion of the model
        since it fell, one after another as they came: the figures of moving them at each."""
        self._carry_out()
        return tuple(u for u, _ in self._feet)

    def _carry_out(self) -> None:
        if not self._moves:
            return
        carried: deque[tuple[Support, int]] = deque(maxlen=SUPPORT)
        for u, done in self._feet:
            foot = u.foot
            for motion in self._moves[done:]:
                foot = motion.carry(foot)
            carried.append((Support(u.t, foot, u.sensor), 0))
        self._feet, self._moves = carried, []


def range_prediction(line: Line, s: np.ndarray) -> tuple[float, float]:
    """The range h = rho - n . (s - c) a sensor at s predicts for the line, and the second
    entry of H = d h / d (rho, alpha) = (1, -t . (s - c)), in plain floats."""
    (nx, ny), (tx, ty) = line.n.tolist(), line.t.tolist()
    dx, dy = (s - line.c).tolist()
    return line.rho - (nx * dx + ny * dy), -(tx * dx + ty * dy)


class CompositeModel:
    """The model's segments and the pool of unmatched readings; pure and deterministic."""

    def __init__(self, robot: RobotConfig) -> None:
        self.robot = robot
        self.primitives: list[Primitive] = []
        self.pool: list[Reading] = []
        self._ids = itertools.count(1)
        self._predicted = -math.inf

    def predict(self, t: float, pivot: np.ndarray, Q: np.ndarray) -> None:
        """Carry the model to time t: the static process noise since the last prediction,
        and the estimate's error gained meanwhile (Q, 3x3) as a rigid motion about the
        robot at `pivot` (§3.5, eq. 2)."""
        dt = max(t - self._predicted, 0.0) if math.isfinite(self._predicted) else 0.0
        self._predicted = t
        noise, Q_rows, about = STATIC_NOISE * dt, Q.tolist(), pivot.tolist()
        for p in self.primitives:
            C = p.line.C + noise + np.array(rigid_covariance(p.line, about, Q_rows))  # J Q J^T
            p.line = Line(p.line.c, p.line.rho, p.line.alpha, C)

    def move(self, before: np.ndarray, after: np.ndarray) -> None:
        """Carry the model with a correction of the estimate it was placed from, from pose
        `before` to `after`: the segments (and where their readings fell) turn and shift
        rigidly with the robot, so that the model keeps its place relative to the robot,
        as the readings that built it, placed again from the corrected estimates, would."""
        dtheta = wrap(float(after[2] - before[2]))
        motion = Motion.of(before[:2], after[:2], dtheta)
        for p in self.primitives:
            p.move(motion)

    def match(self, reading: Reading) -> tuple[Primitive, float] | None:
        """The segment the reading matches best (§3.6) and its squared Mahalanobis distance."""
        best, best_d2 = None, GATE_1D
        sigma2 = self.robot.sonar_sigma**2
        for p in self.primitives:
            line = p.line
            spread = SIGMAS * math.sqrt(max(float(line.C[1, 1]), 0.0))
            if abs(wrap(line.alpha - reading.axis)) > self.robot.sonar_half_angle + spread:
                continue
            along = line.along(reading.foot(line.n))
            if not p.s0 - EXTEND <= along <= p.s1 + EXTEND:
                continue
            h, h_alpha = range_prediction(line, reading.s)
            (a, b), (c, d) = line.C.tolist()
            HCH = a + (b + c) * h_alpha + d * h_alpha * h_alpha  # H C H^T, H = (1, h_alpha)
            nu = reading.range - h
            d2 = nu * nu / (HCH + sigma2)
            if d2 <= best_d2:
                best, best_d2 = p, d2
        return None if best is None else (best, best_d2)

    def update(self, p: Primitive, reading: Reading) -> None:
        """The Kalman update of a segment by a reading it matched (§3.7, eqs. 5-7)."""
        line = p.line
        h, h_alpha = range_prediction(line, reading.s)  # H = (1, h_alpha)
        nu = reading.range - h
        (a, b), (c, d) = line.C.tolist()
        CH = (a + b * h_alpha, c + d * h_alpha)  # C H^T
        HC = (a + h_alpha * c, b + h_alpha * d)  # H C
        S = HC[0] + HC[1] * h_alpha + self.robot.sonar_sigma**2  # H C H^T + sigma^2
        K = (CH[0] / S, CH[1] / S)  # K = C H^T S^-1
        rho, alpha = line.rho + K[0] * nu, line.alpha + K[1] * nu  # z := z + K nu
        C = ((a - K[0] * HC[0], b - K[0] * HC[1]), (c - K[1] * HC[0], d - K[1] * HC[1]))
        across = (C[0][1] + C[1][0]) / 2  # C := C - K H C, symmetrised
        C_new = np.array([[C[0][0], across], [across, C[1][1]]])
        p.line = Line(line.c, rho, wrap(alpha), C_new)
        self._lengthen(p, reading)
        p.matched = True

    def _lengthen(self, p: Primitive, reading: Reading) -> None:
        foot = reading.foot(p.line.n)
        along = p.line.along(foot)
        p.s0, p.s1 = min(p.s0, along), max(p.s1, along)
        p.add_support(Support(reading.t, (float(foot[0]), float(foot[1])), reading.sensor))
        middle = (p.s0 + p.s1) / 2
        if abs(middle) > REANCHOR:
            shift = middle
            p.line = p.line.about(p.line.at(middle))
            p.s0, p.s1 = p.s0 - shift, p.s1 - shift

    def observe(self, reading: Reading) -> Primitive | None:
        """Match a reading and update its segment; an unmatched one joins the pool."""
        found = self.match(reading)
        if found is None:
            self.pool.append(reading)
            return None
        self.update(found[0], reading)
        return found[0]

    def pair(self, t: float, window: PoseWindow) -> list[Primitive]:
        """New segments from the pool (§3.8): each newest unmatched reading with the pooled
        reading of the same or an adjacent sensor whose pair is coherent and whose foot is
        nearest; the pooled readings that fall on the new segment join it."""
        self.pool = [
            again(r, window, self.robot)
            for r in self.pool
            if r.t >= t - POOL_TIME and window.holds(r.index)
        ]
        created = []
        count = len(self.robot.sonars)
        for reading in sorted(self.pool, key=lambda r: -r.t):
            if reading not in self.pool:
                continue
            best, best_gap = None, PAIR_GAP
            for other in self.pool:
                if other is reading or (reading.sensor - other.sensor) % count not in (
                    0,
                    1,
                    count - 1,
                ):
                    continue
                fitted = segments.fit(
                    [other, reading], self.robot.sonar_half_angle, self.robot.sonar_sigma
                )
                if fitted is None or not segments.coherent(
                    fitted, self.robot.sonar_sigma, FIT_SLACK
                ):
                    continue
                gap = 2 * fitted.segment.half_length
                if gap <= best_gap:
                    best, best_gap = fitted, gap
            if best is None:
                continue
            group = list(best.readings)
            self.pool = [r for r in self.pool if r not in group]
            p = self._create(best)
            for other in list(self.pool):
                if self._fits(p, other):
                    self.pool.remove(other)
                    self.update(p, other)
                    p.waiting.append(other)
            created.append(p)
        return created

    def _fits(self, p: Primitive, reading: Reading) -> bool:
        found = self.match(reading)
        return found is not None and found[0] is p

    def _create(self, fitted: segments.Fit) -> Primitive:
        line = Line(
            fitted.line.c, fitted.line.rho, fitted.line.alpha, fitted.C_ranges + NEW_COVARIANCE
        )
        p = Primitive(next(self._ids), line, fitted.segment.s0, fitted.segment.s1)
        for reading in fitted.readings:
            foot = reading.foot(line.n)
            p.add_support(Support(reading.t, (float(foot[0]), float(foot[1])), reading.sensor))
            p.waiting.append(reading)
        p.matched = True
        self.primitives.append(p)
        return p

    def end_cycle(self, robot_xy: np.ndarray) -> None:
        """The confidence of every segment at the end of a ring turn (§3.8), then the
        forgetting of those out of focus and the fusion of duplicates."""
        kept = []
        for p in self.primitives:
            if p.new:
                p.confidence, p.new = 1, False
            else:
                p.confidence -= 1
                if p.matched:
                    p.confidence = min(p.confidence + 2, MAX_CONFIDENCE)
            p.matched = False
            if p.confidence > 0 and _distance(p.segment, robot_xy) <= FOCUS:
                kept.append(p)
        self.primitives = kept
        self._fuse()

    def _fuse(self) -> None:
        """Fuse segments whose lines agree within the 2-D gate and whose extents meet."""
        merged = True
        while merged:
            merged = False
            for a, b in itertools.combinations(sorted(self.primitives, key=lambda p: p.id), 2):
                if _same_surface(a, b):
                    _absorb(a, b)
                    self.primitives.remove(b)
                    merged = True
                    break


def _distance(segment: Segment, p: np.ndarray) -> float:
    a, b = segment.ends
    d = b - a
    length2 = float(d @ d)
    u = 0.0 if length2 == 0 else min(max(float((p - a) @ d) / length2, 0.0), 1.0)
    return float(np.linalg.norm(p - (a + u * d)))


def _same_surface(a: Primitive, b: Primitive) -> bool:
    if math.cos(a.line.alpha - b.line.alpha) <= 0:
        return False
    bb = b.line.about(a.line.c)
    d = np.array([a.line.rho - bb.rho, wrap(a.line.alpha - bb.alpha)])
    if small.quadratic(d, a.line.C + bb.C) > GATE_2D:
        return False
    lo, hi = sorted(a.line.along(e) for e in b.segment.ends)
    return lo <= a.s1 + EXTEND and hi >= a.s0 - EXTEND


def _absorb(a: Primitive, b: Primitive) -> None:
    """a := the Kalman fusion of a and b (b about a's reference point), extents joined."""
    bb = b.line.about(a.line.c)
    d = difference(bb, a.line)
    K = a.line.C @ np.linalg.inv(a.line.C + bb.C)
    z = a.line.z + K @ d
    C = a.line.C - K @ a.line.C
    ends = [a.line.at(a.s0), a.line.at(a.s1), *b.segment.ends]
    a.line = Line(a.line.c, float(z[0]), wrap(float(z[1])), (C + C.T) / 2)
    along = [a.line.along(e) for e in ends]
    a.s0, a.s1 = min(along), max(along)
    a.confidence = max(a.confidence, b.confidence)
    a.matched = a.matched or b.matched
    a.new = a.new and b.new
    for u in sorted(b.support, key=lambda s: s.t):
        a.add_support(u)
