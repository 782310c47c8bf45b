"""The composite model's interface procedures (§2.4): the model is never handed out whole;
other parts of the system ask it questions and get geometry and names back.

- `free_distance`: how far the robot can go along a ray from a pose before its body, a
  corridor of the given width centred on the ray, meets a model segment: what a behaviour
  needs to slow and stop short of an obstacle.
- `segments_near`: the model segments passing within a radius of a point.

Both look only at segments of at least the confidence asked (the model's new segments are
often noise, §3.8). They take the model's segments, or a `ModelView`'s: the model frozen
at one instant, which a node answers its queries from while the model goes on. `checked_free`
and `checked_near` refuse a query no robot could mean (a WireError naming the field).
"""

from __future__ import annotations

import math
from collections.abc import Iterable
from dataclasses import dataclass

import numpy as np

from ronde import wire
from ronde.perception.lines import Segment, point_segment_distance
from ronde.perception.model import Primitive

MIN_CONFIDENCE = 2  # a segment seen in two ring turns at least
MAX_REACH = 50.0  # m: a ray or radius longer than any building the model can hold
MAX_WIDTH = 10.0  # m: a body wider than this is no robot's


@dataclass(frozen=True)
class Seen:
    """What the interface procedures read of a model segment."""

    id: int
    segment: Segment
    confidence: int
    explained: str | None


@dataclass(frozen=True)
class ModelView:
    """The model's segments at time t, frozen."""

    t: float
    segments: tuple[Seen, ...]

    @classmethod
    def of(cls, t: float, primitives: Iterable[Primitive]) -> ModelView:
        return cls(t, tuple(Seen(p.id, p.segment, p.confidence, p.explained) for p in primitives))

    def message(self) -> wire.PerceptionModel:
        """The model as it is published on `perception/model`."""
        segments = []
        for seen in self.segments:
            line = seen.segment.line
            a, b = seen.segment.ends
            segments.append(
                wire.ModelSegment(
                    id=seen.id,
                    c=(float(line.c[0]), float(line.c[1])),
                    rho=line.rho,
                    alpha=line.alpha,
                    cov=line.C.tolist(),
                    a=(float(a[0]), float(a[1])),
                    b=(float(b[0]), float(b[1])),
                    confidence=seen.confidence,
                    explained=seen.explained,
                )
            )
        return wire.PerceptionModel(t=self.t, segments=segments)


Surveyed = Primitive | Seen


def _finite(query: wire.Message, names: tuple[str, ...]) -> None:
    for name in names:
        value = getattr(query, name)
        if not math.isfinite(value):
            raise wire.WireError(
                f"{type(query).__name__}.{name}: expected a finite number, got {value!r}"
            )


def _within(query: wire.Message, name: str, high: float) -> None:
    value = getattr(query, name)
    if not 0.0 < value <= high:
        raise wire.WireError(
            f"{type(query).__name__}.{name}: expected a value within (0, {high:g}] m, got {value!r}"
        )


def checked_free(query: wire.FreeDistanceQuery) -> wire.FreeDistanceQuery:
    """The query, or WireError naming the field no robot could mean."""
    _finite(query, ("x", "y", "theta", "width", "reach"))
    _within(query, "width", MAX_WIDTH)
    _within(query, "reach", MAX_REACH)
    return query


def checked_near(query: wire.NearQuery) -> wire.NearQuery:
    """The query, or WireError naming the field no robot could mean."""
    _finite(query, ("x", "y", "radius"))
    _within(query, "radius", MAX_REACH)
    return query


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
    primitives: Iterable[Surveyed],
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
        float(best), None if hit is None else hit.id, None if hit is None else hit.explained
    )


def segments_near(
    primitives: Iterable[Surveyed],
    point: tuple[float, float],
    radius: float,
    min_confidence: int = MIN_CONFIDENCE,
) -> list[Surveyed]:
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
