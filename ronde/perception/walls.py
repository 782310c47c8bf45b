"""The pre-stored map's surfaces as segments (§2.4): every wall piece and every door, and
what among them explains a segment the robot perceives.

A perceived segment is explained by a surface the map expects (a wall piece, or a door the
map says is closed) when their lines agree within the chi-square gate of two degrees of
freedom, counting the segment's own covariance and the pose estimate's (the segment was
placed from it: a small rigid motion dX of the estimate moves the line by J dX, J from
ronde.perception.lines.rigid_jacobian about the robot) and never less than POSE_FLOOR, and
when the segment lies along the surface (its extent overlaps the surface's, give or take
OVERLAP_MARGIN). The floor keeps a filter that has drifted a few sigma (as a consistent one
does now and then, in a stretch without walls) from losing every wall to the gate and so
every chance to come back; it is small beside what sets an obstacle apart from a wall (a
box 0.3 m in front of a wall is 6 floor sigmas off it). Doors the map
says are open are kept apart: a segment explained by one of them is a door closed.
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass

import numpy as np

from ronde.angles import wrap
from ronde.perception import small
from ronde.perception.lines import Line, Segment, difference, rigid_covariance, segment_between
from ronde.places.model import PlaceNetwork

GATE_2D_99 = 9.21  # chi-square, 2 degrees of freedom, 99 %
OVERLAP_MARGIN = 0.15  # m
ON_MARGIN = 0.1  # m beyond a surface's ends that a foot still counts as on it
POSE_FLOOR = np.diag([0.05**2, math.radians(5.0) ** 2])  # the least pose covariance of a line


@dataclass(frozen=True)
class Surface:
    """One straight piece of the map: a wall piece or a door."""

    name: str  # "wall:<i>.<j>" or "door:<name>"
    segment: Segment
    door: str | None = None
    open: bool = False  # doors only: what the map says

    @property
    def expected(self) -> bool:
        """Whether the map says the robot hears it: a wall, or a door it says is closed."""
        return not self.open


def surfaces(network: PlaceNetwork) -> list[Surface]:
    """Every wall piece and every door of the map."""
    found = []
    for i, wall in enumerate(network.walls):
        for j, (a, b) in enumerate(itertools.pairwise(wall)):
            if tuple(a) != tuple(b):
                found.append(Surface(f"wall:{i}.{j}", segment_between(np.array(a), np.array(b))))
    for name, door in network.doors.items():
        a, b = (np.array(p, dtype=float) for p in door.segment)
        if tuple(a) != tuple(b):
            found.append(Surface(f"door:{name}", segment_between(a, b), door=name, open=door.open))
    return found


def mahalanobis(segment: Segment, C: np.ndarray, surface: Surface) -> float:
    """The squared Mahalanobis distance between a segment's line (covariance C, pose
    uncertainty included) and a surface's exact line."""
    d = difference(segment.line, surface.segment.line)
    return small.quadratic(d, C)


def overlap(segment: Segment, surface: Surface, margin: float = OVERLAP_MARGIN) -> float:
    """How far the segment's extent, projected on the surface's line, overlaps the
    surface's (negative: the gap between them)."""
    line = surface.segment.line
    a, b = (line.along(p) for p in segment.ends)
    lo, hi = min(a, b), max(a, b)
    return min(hi, surface.segment.s1 + margin) - max(lo, surface.segment.s0 - margin)


def pose_covariance(line: Line, robot_xy: np.ndarray, C_pose: np.ndarray) -> np.ndarray:
    """What the pose estimate's covariance adds to a line placed from it: J C J^T, and at
    least POSE_FLOOR."""
    return np.array(rigid_covariance(line, robot_xy.tolist(), C_pose.tolist())) + POSE_FLOOR


class Surfaces:
    """Surfaces with their lines' parameters stacked once, n . (p - c) = rho with tangent t
    and foot f = c + rho n (ronde.perception.lines), so that a segment is tested against all
    of them at once."""

    def __init__(self, surfaces: list[Surface]) -> None:
        self.surfaces = surfaces
        lines = [s.segment.line for s in surfaces]
        self.c = np.array([line.c for line in lines], dtype=float).reshape(-1, 2)
        self.rho = np.array([line.rho for line in lines], dtype=float)
        self.alpha = np.array([line.alpha for line in lines], dtype=float)
        self.n = np.array([line.n for line in lines], dtype=float).reshape(-1, 2)
        self.t = np.array([line.t for line in lines], dtype=float).reshape(-1, 2)
        self.foot = self.c + self.rho[:, None] * self.n
        self.s0 = np.array([s.segment.s0 for s in surfaces], dtype=float)
        self.s1 = np.array([s.segment.s1 for s in surfaces], dtype=float)

    def overlap(self, segment: Segment, margin: float = OVERLAP_MARGIN) -> np.ndarray:
        """`overlap` of the segment with each surface."""
        a, b = ((self.t * (p - self.foot)).sum(axis=1) for p in segment.ends)
        lo, hi = np.minimum(a, b), np.maximum(a, b)
        return np.minimum(hi, self.s1 + margin) - np.maximum(lo, self.s0 - margin)

    def mahalanobis(self, segment: Segment, C: np.ndarray) -> np.ndarray:
        """`mahalanobis` of the segment's line from each surface's: d = difference(line,
        surface's line) (the surface's facing the segment's normal, about its reference
        point), d^T C^-1 d."""
        line = segment.line
        flip = np.cos(self.alpha - line.alpha) < 0
        sign = np.where(flip, -1.0, 1.0)
        alpha = np.where(flip, wrap(self.alpha + math.pi), self.alpha)
        n = np.column_stack([np.cos(alpha), np.sin(alpha)])
        rho = sign * self.rho + (n * (self.c - line.c)).sum(axis=1)  # rho' = rho + n . (c - c')
        d0, d1 = line.rho - rho, wrap(line.alpha - alpha)
        (a, b), (c, d) = C.tolist()
        return (d * d0 * d0 - (b + c) * d0 * d1 + a * d1 * d1) / (a * d - b * c)


def explaining(
    segment: Segment, C: np.ndarray, candidates: Surfaces, gate: float = GATE_2D_99
) -> Surface | None:
    """Among the `candidates` whose line agrees with the segment's within the gate, the one
    the segment overlaps most (pieces in line, a wall and the door in it, agree alike);
    None when none does."""
    best, best_overlap = None, 0.0
    shared = candidates.overlap(segment).tolist()
    distance = candidates.mahalanobis(segment, C).tolist()
    for surface, overlaps, d2 in zip(candidates.surfaces, shared, distance, strict=True):
        if overlaps > best_overlap and d2 <= gate:
            best, best_overlap = surface, overlaps
    return best


def on_surface(foot: np.ndarray, surface: Surface, tolerance: float) -> bool:
    """Whether a foot lies on the surface: within `tolerance` of its line and along it
    between its ends, give or take ON_MARGIN."""
    line = surface.segment.line
    if abs(line.distance(foot)) > tolerance:
        return False
    s = line.along(foot)
    return surface.segment.s0 - ON_MARGIN <= s <= surface.segment.s1 + ON_MARGIN
