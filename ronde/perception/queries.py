"""The composite model's interface procedures (§2.4): the model is never handed out whole;
other parts of the system ask it questions and get geometry and names back.

- `free_distance`: how far the robot can go along a ray from a pose before its body, a
  corridor of the given width centred on the ray, meets a model segment: what a behaviour
  needs to slow and stop short of an obstacle.
- `segments_near`: the model segments passing within a radius of a point.

Both look only at segments of at least the confidence asked (the model's new segments are
often noise, §3.8).
"""

from __future__ import annotations

import math
from collections.abc import Iterable
from dataclasses import dataclass

import numpy as np

from ronde.perception.lines import point_segment_distance
from ronde.perception.model import Primitive

MIN_CONFIDENCE = 2  # a segment seen in two ring turns at least


@dataclass(frozen=True)
class FreeDistance:
    """The answer of `free_distance`: how far is free, and what stops it (a segment id)."""

    distance: float  # m along the ray from the pose
    blocked_by: int | None  # the model segment met first, None when free to `reach`
    explained: str | None  # the map surface that explains it, if any


def crossing(a: np.ndarray, b: np.ndarray, half_width: float) -> float | None:
    """The nearest u >= 0 of the segment from a to b (in the ray's frame: u along, v
    across) within |v| <= half_width; None when it does not enter that corridor ahead."""
    (ua, va), (ub, vb) = a, b
    lo, hi = 0.0, 1.0  # the part of the segment, a + s (b - a), with |v| <= half_width
    dv = vb - va
    if dv == 0.0:
        if abs(va) > half_width:
            return None
    else:
        s1, s2 = (-half_width - va) / dv, (half_width - va) / dv
        lo, hi = max(lo, min(s1, s2)), min(hi, max(s1, s2))
        if lo > hi:
            return None
    u_lo, u_hi = ua + lo * (ub - ua), ua + hi * (ub - ua)
    if max(u_lo, u_hi) < 0.0:
        return None
    return max(min(u_lo, u_hi), 0.0)


def free_distance(
    primitives: Iterable[Primitive],
    pose: tuple[float, float, float],
    width: float,
    reach: float,
    min_confidence: int = MIN_CONFIDENCE,
) -> FreeDistance:
    """The free distance along the ray from (x, y) in direction theta, for a body `width`
    wide, up to `reach`."""
    x, y, theta = pose
    c, s = math.cos(theta), math.sin(theta)
    R = np.array([[c, s], [-s, c]])  # building -> ray frame
    best, hit = reach, None
    for p in primitives:
        if p.confidence < min_confidence:
            continue
        a, b = (R @ (end - np.array([x, y])) for end in p.segment.ends)
        u = crossing(a, b, width / 2)
        if u is not None and u < best:
            best, hit = u, p
    return FreeDistance(
        best, None if hit is None else hit.id, None if hit is None else hit.explained
    )


def segments_near(
    primitives: Iterable[Primitive],
    point: tuple[float, float],
    radius: float,
    min_confidence: int = MIN_CONFIDENCE,
) -> list[Primitive]:
    """The segments passing within `radius` of the point, nearest first."""
    q = np.asarray(point, dtype=float)
    found = []
    for p in primitives:
        if p.confidence < min_confidence:
            continue
        d = point_segment_distance(q, *p.segment.ends)
        if d <= radius:
            found.append((d, p.id, p))
    return [p for _, _, p in sorted(found, key=lambda f: (f[0], f[1]))]
