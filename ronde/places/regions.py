"""The area a region covers: the convex hull of its places, widened by a margin.

The rules watch it, the scorer judges alarms against it and the map draws it, all the same.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

from ronde.places.model import PlaceNetwork, Point

REGION_MARGIN = 1.5  # m: a region's area is the hull of its places widened by this


def region_points(network: PlaceNetwork, region: str) -> list[Point]:
    """The positions of a region's places."""
    return [(network.places[n].x, network.places[n].y) for n in network.regions[region]]


def in_region(network: PlaceNetwork, region: str, p: Point, margin: float = REGION_MARGIN) -> bool:
    """Whether p lies in the region's area."""
    return region in network.regions and in_area(region_points(network, region), p, margin)


def ring(x: float, y: float, radius: float, count: int = 24) -> list[Point]:
    """`count` points on the circle of `radius` around (x, y)."""
    return [
        (
            x + radius * math.cos(2 * math.pi * i / count),
            y + radius * math.sin(2 * math.pi * i / count),
        )
        for i in range(count)
    ]


def region_outline(
    network: PlaceNetwork, region: str, margin: float = REGION_MARGIN
) -> list[Point]:
    """A polygon of the region's area (its hull widened by `margin`), counter-clockwise."""
    return convex_hull([p for x, y in region_points(network, region) for p in ring(x, y, margin)])


def in_area(points: Sequence[Point], p: Point, margin: float) -> bool:
    """Whether p is inside the convex hull of `points` or within `margin` of it."""
    hull = convex_hull(points)
    if len(hull) >= 3 and all(_cross(a, b, p) >= 0.0 for a, b in _edges(hull)):
        return True
    if len(hull) == 1:
        return math.dist(hull[0], p) <= margin
    return min(distance_to_segment(p, a, b) for a, b in _edges(hull)) <= margin


def distance_to_segment(p: Point, a: Point, b: Point) -> float:
    """The distance from p to the segment a-b."""
    dx, dy = b[0] - a[0], b[1] - a[1]
    span = dx * dx + dy * dy
    s = 0.0 if span == 0.0 else ((p[0] - a[0]) * dx + (p[1] - a[1]) * dy) / span
    s = min(max(s, 0.0), 1.0)
    return math.hypot(p[0] - (a[0] + s * dx), p[1] - (a[1] + s * dy))


def convex_hull(points: Sequence[Point]) -> list[Point]:
    """Counter-clockwise, without collinear points (Andrew's monotone chain)."""
    ordered = sorted(set(points))
    if len(ordered) <= 2:
        return ordered

    def half(chain: list[Point]) -> list[Point]:
        kept: list[Point] = []
        for q in chain:
            while len(kept) >= 2 and _cross(kept[-2], kept[-1], q) <= 0.0:
                kept.pop()
            kept.append(q)
        return kept[:-1]

    return half(ordered) + half(ordered[::-1])


def _cross(o: Point, a: Point, b: Point) -> float:
    return (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0])


def _edges(hull: list[Point]) -> list[tuple[Point, Point]]:
    return [(hull[i], hull[(i + 1) % len(hull)]) for i in range(len(hull))]
