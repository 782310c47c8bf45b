"""Tracks of unexpected echoes: obstacles and intruders (docs/design.md §3.5).

A sonar echo says only that something lies at its range somewhere across the beam: on an arc
of the range's radius about the sensor, within the beam's half-angle of its axis. Unexpected
echoes are grouped by nearest neighbour into tracks (an echo joins the track whose position
lies nearest its arc, within GATE plus how far a walker gets since the track was last
seen). A track is confirmed once it holds CONFIRM_ECHOES echoes over CONFIRM_SPAN seconds
and dies when unseen for LIFETIME seconds.

A confirmed track is an "obstacle" when something static explains its echoes, each arc
within STATIC_TOLERANCE plus SIGMAS sigma of the echo's position (from the pose's
uncertainty): one point on every arc (a post, a standing person), or one line that every
beam meets square-on within its half-angle (a box side, a closed door, whose echoes slide
along it as the robot passes, by the specular rule).
Otherwise a point moving at constant velocity is fitted to the arcs, and the track is an
"intruder" when that speed exceeds INTRUDER_SPEED; it stays one. A confirmed track is
reported on confirmation, when it becomes an intruder, and every REPORT_EVERY seconds.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Sequence
from dataclasses import dataclass, field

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
STATIC_TOLERANCE = 0.1  # m: how far an arc may lie from a static explanation, beyond
SIGMAS = 3.0  # sigma of the echo's position
INTRUDER_SPEED = 0.25  # m/s
REPORT_EVERY = 1.0  # s
ITERATIONS = 500  # at most, of the fits' alternating projections
CONVERGED = 1e-6  # m: the fits stop when no estimate moves further in an iteration
LINE_STEPS = 16  # line normals tried across the beams' common window


class Arcs:
    """The arcs of some echoes: radius the range about the sensor, within the half-angle of
    the beam's axis."""

    def __init__(self, echoes: Sequence[Echo], half_angle: float) -> None:
        self.origins = np.array([e.origin for e in echoes], dtype=float).reshape(-1, 2)
        self.axes = np.array([e.axis for e in echoes], dtype=float)
        self.ranges = np.array([e.range for e in echoes], dtype=float)
        self.half_angle = half_angle

    def nearest(self, points: np.ndarray) -> np.ndarray:
        """For each arc, its point nearest to the matching row of `points` (n x 2)."""
        d = points - self.origins
        off = wrap(np.arctan2(d[:, 1], d[:, 0]) - self.axes)
        direction = self.axes + np.clip(off, -self.half_angle, self.half_angle)
        return self.origins + self.ranges[:, None] * np.column_stack(
            (np.cos(direction), np.sin(direction))
        )

    def distances(self, points: np.ndarray) -> np.ndarray:
        """Each arc's distance from the matching row of `points`."""
        return np.linalg.norm(points - self.nearest(points), axis=1)


def arc_distance(q: Point, echo: Echo, half_angle: float) -> float:
    """How far q lies from the echo's arc."""
    return float(Arcs([echo], half_angle).distances(np.array([q], dtype=float))[0])


def fit_point(echoes: Sequence[Echo], half_angle: float) -> tuple[Point, np.ndarray]:
    """The static point nearest every arc (least squares, by alternating projections from
    the echoes' axis points) and each arc's distance from it."""
    arcs = Arcs(echoes, half_angle)
    q = np.array([e.point for e in echoes], dtype=float).mean(axis=0)
    for _ in range(ITERATIONS):
        moved = arcs.nearest(np.broadcast_to(q, arcs.origins.shape)).mean(axis=0)
        q, step = moved, float(np.linalg.norm(moved - q))
        if step < CONVERGED:
            break
    at = np.broadcast_to(q, arcs.origins.shape)
    return (float(q[0]), float(q[1])), arcs.distances(at)


def fit_line(echoes: Sequence[Echo], half_angle: float) -> np.ndarray | None:
    """The range residuals of the static line, met square-on, that best explains the echoes
    (smallest largest residual over the line normals within every beam's half-angle); None
    when the beams share no such normal. A line with normal n (towards the sensors) at
    n . q = rho gives a sensor at s the range n . s - rho."""
    reference = wrap(echoes[0].axis + math.pi)
    offsets = [wrap(e.axis + math.pi - reference) for e in echoes]
    low, high = max(offsets) - half_angle, min(offsets) + half_angle
    if low > high:
        return None
    origins = np.array([e.origin for e in echoes])
    ranges = np.array([e.range for e in echoes])
    best = None
    for offset in np.linspace(low, high, LINE_STEPS):
        phi = reference + offset
        rho = origins @ np.array([math.cos(phi), math.sin(phi)]) - ranges
        residuals = np.abs(rho - (rho.max() + rho.min()) / 2)
        if best is None or residuals.max() < best.max():
            best = residuals
    return best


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
    for _ in range(ITERATIONS):
        before = p0 + np.outer(dt, v)
        nearest = arcs.nearest(before)
        p0 = nearest.mean(axis=0)
        v = dt @ (nearest - p0) / spread
        if float(np.abs(p0 + np.outer(dt, v) - before).max()) < CONVERGED:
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
        self._ids = itertools.count(1)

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
        allowed = STATIC_TOLERANCE + SIGMAS * np.array([e.sigma for e in track.echoes])
        point, distances = fit_point(track.echoes, self.half_angle)
        line = fit_line(track.echoes, self.half_angle)
        if np.all(distances <= allowed) or (line is not None and np.all(line <= allowed)):
            track.kind, track.position, track.velocity = "obstacle", point, (0.0, 0.0)
            return
        self._follow(track, point)
        if track.speed > INTRUDER_SPEED:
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
