"""Lines and segments in the building's frame, in the paper's parametric form (§3.1-3.4).

A line is held as (rho, alpha) about a reference point c: its points p satisfy
n . (p - c) = rho with n = (cos alpha, sin alpha), so rho is the signed distance from c and
alpha the normal's direction. With c near the segment, rho and alpha are nearly
uncorrelated and a Kalman update on them is well conditioned (about the building's origin,
a 1 deg change of alpha moves rho by 0.2 m at 10 m). The tangent t = (-sin alpha,
cos alpha) measures positions along the line from the foot of c, f = c + rho n; a segment
is the line with an extent [s0, s1] along t: midpoint f + (s0 + s1)/2 t, half-length
(s1 - s0)/2, direction alpha + pi/2.

For a surface heard by sonar, n points from the sensors toward the surface (the direction
of the echo), so the sensors lie where n . (p - c) < rho.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Generic, TypeVar

import numpy as np

from ronde.angles import wrap

T = TypeVar("T")


class _once(Generic[T]):
    """A property computed on first read and kept in the instance: functools'
    cached_property without the lock it takes on that read under Python 3.11 (perception
    makes lines by the thousand). Two threads reading it at once compute the same value."""

    def __init__(self, compute: Callable[..., T]) -> None:
        self.compute = compute
        self.name = compute.__name__

    def __get__(self, line: object, owner: type | None = None) -> T:
        if line is None:  # read from the class
            return self  # type: ignore[return-value]
        value = self.compute(line)
        line.__dict__[self.name] = value  # read from there from then on
        return value


def normal(alpha: float) -> np.ndarray:
    """n = (cos alpha, sin alpha)."""
    return np.array([math.cos(alpha), math.sin(alpha)])


def tangent(alpha: float) -> np.ndarray:
    """t = (-sin alpha, cos alpha) = dn / d alpha."""
    return np.array([-math.sin(alpha), math.cos(alpha)])


@dataclass(frozen=True)
class Line:
    """n . (p - c) = rho, n = (cos alpha, sin alpha), with the covariance of (rho, alpha)."""

    c: np.ndarray  # reference point (2)
    rho: float
    alpha: float
    C: np.ndarray  # 2x2 covariance of (rho, alpha)

    @_once
    def n(self) -> np.ndarray:
        """The normal (computed once, when first asked)."""
        return normal(self.alpha)

    @_once
    def t(self) -> np.ndarray:
        """The tangent (computed once, when first asked)."""
        return tangent(self.alpha)

    @_once
    def foot(self) -> np.ndarray:
        """f = c + rho n, the origin of positions along the line (computed once)."""
        return self.c + self.rho * self.n

    @property
    def z(self) -> np.ndarray:
        """The parameter vector (rho, alpha)."""
        return np.array([self.rho, self.alpha])

    def distance(self, p: np.ndarray) -> float:
        """Signed distance of p from the line, positive on the side n points to."""
        return float(self.n @ (np.asarray(p) - self.c)) - self.rho

    def along(self, p: np.ndarray) -> float:
        """Position of p's projection along the line, from the foot of c."""
        return float(self.t @ (np.asarray(p) - self.foot))

    def at(self, s: float) -> np.ndarray:
        """The point at position s along the line."""
        return self.foot + s * self.t

    def about(self, c: np.ndarray) -> Line:
        """The same line about another reference point c': rho' = rho + n . (c - c'),
        covariance through J = [[1, t . (c - c')], [0, 1]]."""
        c = np.asarray(c, dtype=float)
        J = reanchor_jacobian(self.alpha, self.c - c)
        return Line(
            c=c, rho=self.rho + float(self.n @ (self.c - c)), alpha=self.alpha, C=J @ self.C @ J.T
        )

    def moved(self, pivot: np.ndarray, to: np.ndarray, dtheta: float) -> Line:
        """The line carried by a rigid motion: turned by dtheta about `pivot`, which goes
        to `to`. Its reference point goes along, so rho and the covariance stay."""
        c, s = math.cos(dtheta), math.sin(dtheta)
        (x, y), (px, py), (tx, ty) = self.c.tolist(), pivot.tolist(), to.tolist()
        dx, dy = x - px, y - py
        moved = np.array([tx + (c * dx - s * dy), ty + (s * dx + c * dy)])
        return Line(c=moved, rho=self.rho, alpha=wrap(self.alpha + dtheta), C=self.C)

    def facing(self, alpha: float) -> Line:
        """The same line with its normal the one of (alpha, alpha + pi) nearer to alpha."""
        if math.cos(self.alpha - alpha) >= 0:
            return self
        return Line(c=self.c, rho=-self.rho, alpha=wrap(self.alpha + math.pi), C=self.C)


def reanchor_jacobian(alpha: float, offset: np.ndarray) -> np.ndarray:
    """d (rho', alpha) / d (rho, alpha) for a reference point moved by -offset (c' = c - offset)."""
    return np.array([[1.0, float(tangent(alpha) @ offset)], [0.0, 1.0]])


def difference(a: Line, b: Line) -> np.ndarray:
    """a - b as (rho, alpha), b brought about a's reference point and facing a's normal, the
    angle wrapped."""
    b = b.facing(a.alpha).about(a.c)
    return np.array([a.rho - b.rho, wrap(a.alpha - b.alpha)])


def through(p: np.ndarray, q: np.ndarray, towards: np.ndarray | None = None) -> Line:
    """The exact line through p and q about their midpoint, its normal facing away from
    `towards` when given (the side the sensors are on)."""
    p, q = np.asarray(p, dtype=float), np.asarray(q, dtype=float)
    d = q - p
    alpha = math.atan2(d[1], d[0]) - math.pi / 2
    mid = (p + q) / 2
    line = Line(c=mid, rho=0.0, alpha=wrap(alpha), C=np.zeros((2, 2)))
    if towards is not None and line.distance(towards) > 0:
        line = Line(c=mid, rho=0.0, alpha=wrap(alpha + math.pi), C=line.C)
    return line


def rigid_jacobian(line: Line, pivot: np.ndarray) -> np.ndarray:
    """d (rho, alpha) / d (dx, dy, dtheta) of the line moved by a small rigid motion of the
    frame: rotation dtheta about `pivot`, then translation (dx, dy). The foot f of c moves
    by (dx, dy) + dtheta J90 (f - pivot), n turns by dtheta: d rho = n . (dx, dy) -
    dtheta t . (f - pivot), d alpha = dtheta."""
    n, t = line.n, line.t
    lever = float(t @ (line.foot - np.asarray(pivot)))
    return np.array([[n[0], n[1], -lever], [0.0, 0.0, 1.0]])


def rigid_covariance(
    line: Line, pivot: Sequence[float], Q: Sequence[Sequence[float]]
) -> list[list[float]]:
    """J Q J^T for J = rigid_jacobian(line, pivot) = [[n_x, n_y, -lever], [0, 0, 1]] and a
    3x3 Q (by rows), written out in plain floats: with u = (n_x, n_y, -lever), J Q J^T =
    [[u . Q u, u . Q_theta], [(Q u)_theta, Q_theta theta]], Q_theta Q's last column."""
    (nx, ny), (tx, ty), (fx, fy) = line.n.tolist(), line.t.tolist(), line.foot.tolist()
    u = (nx, ny, -(tx * (fx - pivot[0]) + ty * (fy - pivot[1])))
    Qu = [row[0] * u[0] + row[1] * u[1] + row[2] * u[2] for row in Q]
    across = u[0] * Q[0][2] + u[1] * Q[1][2] + u[2] * Q[2][2]
    return [[u[0] * Qu[0] + u[1] * Qu[1] + u[2] * Qu[2], across], [Qu[2], Q[2][2]]]


@dataclass(frozen=True)
class Segment:
    """A line with an extent [s0, s1] along its tangent."""

    line: Line
    s0: float
    s1: float

    @property
    def midpoint(self) -> np.ndarray:
        return self.line.at((self.s0 + self.s1) / 2)

    @property
    def half_length(self) -> float:
        return (self.s1 - self.s0) / 2

    @property
    def orientation(self) -> float:
        """Direction of the segment, alpha + pi/2, wrapped."""
        return wrap(self.line.alpha + math.pi / 2)

    @property
    def ends(self) -> tuple[np.ndarray, np.ndarray]:
        return self.line.at(self.s0), self.line.at(self.s1)


def segment_between(a: np.ndarray, b: np.ndarray) -> Segment:
    """The exact segment from a to b, about its midpoint."""
    line = through(a, b)
    return (
        Segment(line, line.along(a), line.along(b))
        if line.along(a) <= line.along(b)
        else (Segment(line, line.along(b), line.along(a)))
    )


def point_segment_distance(p: np.ndarray, a: np.ndarray, b: np.ndarray) -> float:
    """The distance from p to the segment from a to b."""
    p, a, b = (np.asarray(v, dtype=float) for v in (p, a, b))
    d = b - a
    length2 = float(d @ d)
    u = 0.0 if length2 == 0.0 else min(max(float((p - a) @ d) / length2, 0.0), 1.0)
    return float(np.linalg.norm(p - (a + u * d)))
