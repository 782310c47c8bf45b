"""Tracks of unexpected echoes: obstacles and intruders (docs/design.md §3.5).

A sonar echo says only that something lies at its range somewhere across the beam: on an arc
of the range's radius about the sensor, within the beam's half-angle of its axis. Unexpected
echoes are grouped by nearest neighbour into tracks (an echo joins the track whose position
lies nearest its arc, within GATE plus how far a walker gets since the track was last
seen). A track is confirmed once it holds CONFIRM_ECHOES echoes over CONFIRM_SPAN seconds
and dies when unseen for LIFETIME seconds.

A confirmed track is an "obstacle" when something static explains its echoes, each arc
within SIGMAS sigma of the range noise and of the echo's position (the error of the pose
estimate it was placed from, relative to the others' of the track, when the caller knows
it), plus STATIC_TOLERANCE for a round thing (half the step between the RADII tried): one
round thing, a circle of radius up to the largest of RADII whose centre lies on every
echo's arc lengthened by its radius (a post, a standing person), or one line that every
beam meets square-on within its half-angle (a box side, a closed door, whose echoes slide
along it as the robot passes, by the specular rule). Firings that heard nothing there count
too, when the tracker is told of every firing (`fire`): a static point well inside a beam
that fired, within its range, would have echoed (a round thing echoes whatever the beam's
direction), and a static line met square-on by a beam whose foot falls on the part of it
already heard would have too; a firing that came back with nothing, or with something
further, is a miss. A static explanation stands while at most MISSES misses contradict it
(a sonar drops 2 % of its echoes). This is what shows, within one ring turn, someone walking
across the beams at a steady range: one sensor hears them, the next fires and does not, and
a turn later the next hears them and the first does not; the echoes alone fit a point in
the two beams' overlap.
Otherwise a point moving at constant velocity is fitted to the arcs, and the track is an
"intruder" when that speed exceeds INTRUDER_SPEED or when the misses refute every static
explanation; it stays one. A confirmed track is
reported on confirmation, when it becomes an intruder, and every REPORT_EVERY seconds.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import NamedTuple

import numpy as np

from ronde.angles import wrap
from ronde.perception.echoes import Echo
from ronde.places.model import Point
from ronde.wire import PerceptionEvent

GATE = 0.7  # m from a track's position to an echo's arc
WALK = 1.0  # m/s: how fast a track's object may have gone since it was last seen
CONFIRM_ECHOES = 2  # one beam hears a thing once a ring turn (1.44 s): two fit in 2 s
CONFIRM_SPAN = 0.4  # s from a track's first echo to its last
LIFETIME = 2.0  # s unseen before a track dies
MEMORY = 10.0  # s of echoes a track keeps
MOTION_WINDOW = 3.0  # s of the latest echoes a moving point is fitted to
STATIC_TOLERANCE = 0.025  # m: how far an arc may lie from a round static thing, beyond
SIGMAS = 3.0  # sigma of the echo's position
RANGE_SIGMA = 0.01  # m: the sonar's range noise
INTRUDER_SPEED = 0.1  # m/s
REPORT_EVERY = 1.0  # s
ITERATIONS = 200  # at most, of the fits' alternating projections
CONVERGED = 1e-4  # m: the fits stop when no estimate moves further in an iteration
LINE_STEPS = 32  # line normals tried across the beams' common window
TIE = 0.001  # m: lines whose largest residual is this close to the best's explain as well
MISSES = 1  # misses an old track's round thing survives (dropouts)
DROPOUT = 0.02  # the chance a sonar loses an echo
LINE_LIKELY = DROPOUT / 4  # the least likelihood of its misses, over the lines, a line keeps
YOUNG = 3.0  # s: a track this young explains no miss by a dropout of a round thing's echo
REJUDGE = 1.44  # s between judgements of an older track without echoes: a ring turn
MISS_MARGIN = 0.0  # rad inside a beam to be missed: none; one edge flip is a dropout to MISSES
MISS_RANGE = 0.3  # m beyond the expected range that an echo still counts as hearing it
FOOT_MARGIN = 0.05  # m beyond the line's heard part that a miss still counts
CANDIDATES = 9  # static points tried along each arc
RADII = tuple(0.05 * k for k in range(9))  # m: the round static things tried, up to 0.4 m
HISTORY = 10.0  # s of firings kept
BEFORE = 0.2  # s before a track's first echo whose firings count (the sensors beside it)


class Firing(NamedTuple):
    """One firing of one sensor, placed from the estimated pose: what it heard, if anything
    (a named tuple: one is made for every firing)."""

    t: float
    origin: Point
    axis: float
    range: float | None
    max_range: float


class Arcs:
    """The arcs of some echoes: radius the range (plus `radius`, for the centre of a round
    thing of that radius) about the sensor, within the half-angle of the beam's axis."""

    def __init__(self, echoes: Sequence[Echo], half_angle: float, radius: float = 0.0) -> None:
        self.origins = np.array([e.origin for e in echoes], dtype=float).reshape(-1, 2)
        self.axes = np.array([e.axis for e in echoes], dtype=float)
        self.ranges = np.array([e.range for e in echoes], dtype=float) + radius
        self.half_angle = half_angle

    def nearest(self, points: np.ndarray) -> np.ndarray:
        """For each arc, its point nearest to the matching row of `points` (n x 2), or to
        one point (2) for all."""
        d = points - self.origins
        off = wrap(np.arctan2(d[:, 1], d[:, 0]) - self.axes)
        direction = self.axes + np.minimum(np.maximum(off, -self.half_angle), self.half_angle)
        unit = np.empty_like(self.origins)  # (cos, sin) of the direction, row by row
        np.cos(direction, out=unit[:, 0])
        np.sin(direction, out=unit[:, 1])
        return self.origins + self.ranges[:, None] * unit

    def distances(self, points: np.ndarray) -> np.ndarray:
        """Each arc's distance from the matching row of `points`, or from one point."""
        return np.linalg.norm(points - self.nearest(points), axis=1)


def arc_distance(q: Point, echo: Echo, half_angle: float) -> float:
    """How far q lies from the echo's arc."""
    return float(Arcs([echo], half_angle).distances(np.array([q], dtype=float))[0])


def fit_point(
    echoes: Sequence[Echo], half_angle: float, radius: float = 0.0
) -> tuple[Point, np.ndarray]:
    """The static point nearest every arc (least squares, by alternating projections from
    the echoes' axis points) and each arc's distance from it; with a radius, the centre of
    a round thing of that radius."""
    arcs = Arcs(echoes, half_angle, radius)
    n = len(echoes)
    q = np.array([e.point for e in echoes], dtype=float).sum(axis=0) / n  # their mean
    for _ in range(ITERATIONS):
        moved = arcs.nearest(q).sum(axis=0) / n
        d = moved - q
        q, step = moved, math.sqrt(d.dot(d))  # |moved - q|
        if step < CONVERGED:
            break
    return (float(q[0]), float(q[1])), arcs.distances(q)


def best_line(echoes: Sequence[Echo], half_angle: float) -> tuple[float, float, np.ndarray] | None:
    """The static line, met square-on, that best explains the echoes: its normal phi
    (towards the sensors), rho, and the range residuals; None when the beams share no
    normal (see fit_line). Of normals that explain them as well (within TIE), the middle
    one: the echoes say nothing to prefer an edge of the beams' common window."""
    reference = wrap(echoes[0].axis + math.pi)
    offsets = [wrap(e.axis + math.pi - reference) for e in echoes]
    low, high = max(offsets) - half_angle, min(offsets) + half_angle
    if low > high:
        return None
    origins = np.array([e.origin for e in echoes])
    ranges = np.array([e.range for e in echoes])
    fits = []
    for offset in np.linspace(low, high, LINE_STEPS):
        phi = reference + offset
        rho = origins @ np.array([math.cos(phi), math.sin(phi)]) - ranges
        middle = (rho.max() + rho.min()) / 2
        fits.append((phi, float(middle), np.abs(rho - middle)))
    best = min(float(f[2].max()) for f in fits)
    ties = [f for f in fits if float(f[2].max()) <= best + TIE]
    return ties[len(ties) // 2]


def lines_explaining(
    echoes: Sequence[Echo], half_angle: float, noise: np.ndarray
) -> list[tuple[float, float]]:
    """Every line, met square-on, that explains the echoes within `noise`: (phi, rho) at
    LINE_STEPS normals across the beams' common window."""
    reference = wrap(echoes[0].axis + math.pi)
    offsets = [wrap(e.axis + math.pi - reference) for e in echoes]
    low, high = max(offsets) - half_angle, min(offsets) + half_angle
    if low > high:
        return []
    origins = np.array([e.origin for e in echoes])
    ranges = np.array([e.range for e in echoes])
    found = []
    for offset in np.linspace(low, high, LINE_STEPS):
        phi = reference + offset
        rho = origins @ np.array([math.cos(phi), math.sin(phi)]) - ranges
        middle = (rho.max() + rho.min()) / 2
        if np.all(np.abs(rho - middle) <= noise):
            found.append((phi, float(middle)))
    return found


def fit_line(echoes: Sequence[Echo], half_angle: float) -> np.ndarray | None:
    """The range residuals of the static line, met square-on, that best explains the echoes
    (smallest largest residual over the line normals within every beam's half-angle); None
    when the beams share no such normal. A line with normal n (towards the sensors) at
    n . q = rho gives a sensor at s the range n . s - rho."""
    found = best_line(echoes, half_angle)
    return None if found is None else found[2]


def point_misses(
    q: np.ndarray, firings: Sequence[Firing], half_angle: float, radius: float = 0.0
) -> int:
    """How many firings missed a static round thing centred on q (a point when `radius`
    is 0) that lay well inside their beam within their range: heard nothing, or something
    further than its near side."""
    misses = 0
    for f in firings:
        d = q - np.asarray(f.origin)
        distance = float(np.hypot(*d)) - radius
        if distance >= f.max_range - MISS_RANGE:
            continue
        if abs(wrap(math.atan2(d[1], d[0]) - f.axis)) > half_angle - MISS_MARGIN:
            continue
        if f.range is None or f.range > distance + MISS_RANGE:
            misses += 1
    return misses


def line_misses(
    phi: float, rho: float, echoes: Sequence[Echo], firings: Sequence[Firing], half_angle: float
) -> int:
    """How many firings missed the static line n . q = rho (n = (cos phi, sin phi), towards
    the sensors) that they met square-on, their foot on the part of it the echoes heard."""
    n = np.array([math.cos(phi), math.sin(phi)])
    t = np.array([-n[1], n[0]])
    feet = [np.asarray(e.origin) - e.range * n for e in echoes]
    along = [float(t @ f) for f in feet]
    lo, hi = min(along) - FOOT_MARGIN, max(along) + FOOT_MARGIN
    misses = 0
    for f in firings:
        s = np.asarray(f.origin)
        distance = float(n @ s) - rho
        if not 0 < distance < f.max_range - MISS_RANGE:
            continue
        if abs(wrap(phi + math.pi - f.axis)) > half_angle - MISS_MARGIN:
            continue
        if not lo <= float(t @ (s - distance * n)) <= hi:
            continue
        if f.range is None or f.range > distance + MISS_RANGE:
            misses += 1
    return misses


def fit_motion(
    echoes: Sequence[Echo], half_angle: float, start: Point
) -> tuple[Point, tuple[float, float]]:
    """A point moving at constant velocity nearest every arc at its echo's time, from a
    static start (alternating projections): its position at the last echo and velocity."""
    arcs = Arcs(echoes, half_angle)
    times = np.array([e.t for e in echoes])
    dt = times - times.mean()
    spread = float(dt @ dt)
    p0, v = np.array(start, dtype=float), np.zeros(2)
    if spread == 0.0:  # all at one instant: no motion to see
        return start, (0.0, 0.0)
    n, column = len(echoes), dt[:, None]
    for _ in range(ITERATIONS):
        before = p0 + column * v  # p0 + dt v^T
        nearest = arcs.nearest(before)
        p0 = nearest.sum(axis=0) / n  # their mean
        v = dt @ (nearest - p0) / spread
        if float(np.abs(p0 + column * v - before).max()) < CONVERGED:
            break
    at = p0 + v * float(dt.max())
    return (float(at[0]), float(at[1])), (float(v[0]), float(v[1]))


@dataclass
class Track:
    """Unexpected echoes taken for one object."""

    id: int
    echoes: list[Echo]
    position: Point  # where it was at its last echo
    velocity: tuple[float, float] = (0.0, 0.0)  # m/s, of an intruder
    kind: str | None = None  # "obstacle" or "intruder" once confirmed
    reported: float = -math.inf  # when it was last reported
    reported_kind: str | None = None  # as what
    judged: float = -math.inf  # the firings up to when its kind was last judged from
    first: float = field(init=False)

    def __post_init__(self) -> None:
        self.first = self.echoes[0].t

    @property
    def last(self) -> float:
        return self.echoes[-1].t

    @property
    def speed(self) -> float:
        return math.hypot(*self.velocity)

    @property
    def confirmed(self) -> bool:
        return len(self.echoes) >= CONFIRM_ECHOES and self.last - self.first >= CONFIRM_SPAN

    def predicted(self, t: float) -> Point:
        """Where it is at t, moving on at its velocity."""
        dt = t - self.last
        return self.position[0] + self.velocity[0] * dt, self.position[1] + self.velocity[1] * dt


class Tracker:
    """The tracks of the unexpected echoes seen so far; pure and deterministic."""

    def __init__(self, half_angle: float) -> None:
        self.half_angle = half_angle
        self.tracks: list[Track] = []
        self.firings: list[Firing] = []
        self._ids = itertools.count(1)

    def fire(self, firing: Firing) -> None:
        """Every firing, heard or not, in time order: the misses that refute a static
        explanation."""
        self.firings.append(firing)
        if self.firings[0].t < firing.t - HISTORY - 1.0:  # pruned once a second
            self.firings = [f for f in self.firings if f.t >= firing.t - HISTORY]

    def _firings(self, track: Track, until: float) -> list[Firing]:
        """The firings from just before the track's first echo to `until`."""
        start = track.first - BEFORE
        return [f for f in self.firings if start <= f.t <= until + 1e-9]

    def _static(self, track: Track, noise: np.ndarray, until: float) -> tuple[bool, bool, Point]:
        """Whether a static round thing or line explains the track's echoes (each within
        `noise` of it, and STATIC_TOLERANCE more for a round thing), and whether one does
        misses and all; and the point that best explains the echoes."""
        allowed = noise + STATIC_TOLERANCE
        point = fit_point(track.echoes, self.half_angle)[0]
        rounds = []  # (radius, centre) of the round things the echoes allow
        for radius in RADII:
            centre, distances = fit_point(track.echoes, self.half_angle, radius)
            if np.all(distances <= allowed):
                rounds.append((radius, np.array(centre)))
        lines = lines_explaining(track.echoes, self.half_angle, noise)
        if not (rounds or lines):
            return False, False, point
        firings = self._firings(track, until)
        if not firings:
            return True, True, point
        round_misses = 0 if until - track.first < YOUNG else MISSES
        for radius, centre in rounds:
            arcs = Arcs(track.echoes, self.half_angle, radius)
            for q in [centre, *self._along_arcs(track, radius)]:
                if not np.all(arcs.distances(q) <= allowed):
                    continue
                if point_misses(q, firings, self.half_angle, radius) <= round_misses:
                    return True, True, (float(q[0]), float(q[1]))
        if lines:
            misses = [
                line_misses(phi, rho, track.echoes, firings, self.half_angle) for phi, rho in lines
            ]
            if np.mean(DROPOUT ** np.array(misses)) >= LINE_LIKELY:
                return True, True, point
        return True, False, point

    def _along_arcs(self, track: Track, radius: float) -> list[np.ndarray]:
        """Centres of round things of `radius` tried across every echo's beam."""
        found = []
        for e in track.echoes:
            for off in np.linspace(-self.half_angle, self.half_angle, CANDIDATES):
                a = e.axis + off
                found.append(
                    np.array(e.origin) + (e.range + radius) * np.array([math.cos(a), math.sin(a)])
                )
        return found

    def add(self, echo: Echo) -> Track:
        """Give an unexpected echo to the track nearest its arc, or start a track."""
        best, distance = None, math.inf
        for track in self.tracks:
            d = arc_distance(track.predicted(echo.t), echo, self.half_angle)
            if d <= GATE + WALK * (echo.t - track.last) and d < distance:
                best, distance = track, d
        if best is None:
            best = Track(next(self._ids), [echo], echo.point)
            self.tracks.append(best)
            return best
        best.echoes.append(echo)
        best.echoes = [e for e in best.echoes if e.t >= echo.t - MEMORY]
        self._refit(best)
        return best

    def update(self, t: float) -> list[PerceptionEvent]:
        """At time t: drop the tracks unseen for LIFETIME and report the confirmed ones due:
        newly confirmed, of a new kind, or last reported REPORT_EVERY ago."""
        self.tracks = [track for track in self.tracks if t - track.last <= LIFETIME]
        heard = self.firings[-1].t if self.firings else -math.inf
        for track in self.tracks:  # the firings since its last echo may show it moved
            if not track.confirmed or track.kind == "intruder" or heard <= track.judged:
                continue
            if heard - track.first < YOUNG or heard - track.judged >= REJUDGE:
                self._judge(track, heard)
        events = []
        for track in self.tracks:
            kind = track.kind
            if kind is None:
                continue
            if kind != track.reported_kind or t - track.reported >= REPORT_EVERY - 1e-9:
                track.reported, track.reported_kind = t, kind
                events.append(self._event(t, kind, track))
        return events

    def _refit(self, track: Track) -> None:
        """Refit a track that took an echo and, once confirmed, classify it: "intruder"
        when nothing static explains it and it moves, for good; else "obstacle"."""
        if not track.confirmed:
            track.position = fit_point(track.echoes[-CONFIRM_ECHOES:], self.half_angle)[0]
            return
        if track.kind == "intruder":
            self._follow(track)
            return
        self._judge(track, track.last)

    def _judge(self, track: Track, until: float) -> None:
        """Classify a confirmed track from its echoes and the firings up to `until`."""
        track.judged = until
        noise = SIGMAS * np.hypot(RANGE_SIGMA, np.array([e.sigma for e in track.echoes]))
        by_echoes, static, point = self._static(track, noise, until)
        if static:
            track.kind, track.position, track.velocity = "obstacle", point, (0.0, 0.0)
            return
        self._follow(track, point)
        if track.speed > INTRUDER_SPEED or by_echoes:  # by_echoes: the misses refuted it
            track.kind = "intruder"
        else:
            track.kind, track.velocity = "obstacle", (0.0, 0.0)

    def _follow(self, track: Track, start: Point | None = None) -> None:
        """Fit a moving point to the track's echoes: its position now and its speed."""
        recent = [e for e in track.echoes if e.t >= track.last - MOTION_WINDOW]
        if start is None:
            start = fit_point(recent, self.half_angle)[0]
        track.position, track.velocity = fit_motion(recent, self.half_angle, start)

    @staticmethod
    def _event(t: float, kind: str, track: Track) -> PerceptionEvent:
        x, y = track.position
        detail = {
            "track": track.id,
            "since": track.first,
            "seen": track.last,
            "echoes": len(track.echoes),
            "speed": track.speed,
        }
        return PerceptionEvent(t=t, kind=kind, x=x, y=y, detail=detail)
