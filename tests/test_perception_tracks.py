"""Tracks of unexpected echoes: arcs, static and moving fits, confirmation, reports, kinds."""

from __future__ import annotations

import math
from collections.abc import Callable, Iterator

import numpy as np
import pytest

from ronde.angles import wrap
from ronde.perception import tracks
from ronde.perception.echoes import Echo
from ronde.perception.tracks import Arcs, Tracker, arc_distance, fit_line, fit_motion, fit_point

HALF = math.radians(12.5)
Point = tuple[float, float]


def echo(t: float, origin: Point, axis: float, distance: float) -> Echo:
    """An unexpected echo at `distance` from a sensor at `origin` facing `axis`."""
    point = (origin[0] + distance * math.cos(axis), origin[1] + distance * math.sin(axis))
    return Echo(t, 0, distance, point, origin, axis, 0.0, (), True)


def of_point(t: float, origin: Point, target: Point, off: float = 0.0, radius: float = 0.0) -> Echo:
    """The echo of a round target heard by a sensor whose axis is `off` from it."""
    direction = math.atan2(target[1] - origin[1], target[0] - origin[0])
    return echo(t, origin, direction + off, math.dist(origin, target) - radius)


def ring(
    where: Callable[[float], Point], t0: float, t1: float, radius: float = 0.25
) -> Iterator[Echo]:
    """A ring of 24 sonars at the origin firing in turn every 60 ms: the echoes of a round
    target at where(t), by the simulator's rule for circles."""
    for i, t in enumerate(np.arange(t0, t1, 0.06)):
        axis = 2 * math.pi * (i % 24) / 24
        target = where(float(t))
        off = wrap(math.atan2(target[1], target[0]) - axis)
        if abs(off) <= HALF:
            yield echo(float(t), (0.0, 0.0), axis, math.hypot(*target) - radius)


def feed(tracker: Tracker, heard: Iterator[Echo], step: float = 0.08) -> list:
    """Give the echoes to the tracker a tick at a time: every event and its tick."""
    heard = list(heard)
    events, i = [], 0
    t = heard[0].t
    while i < len(heard):
        t += step
        while i < len(heard) and heard[i].t <= t:
            tracker.add(heard[i])
            i += 1
        events += tracker.update(t)
    return events


def test_the_nearest_point_of_an_arc() -> None:
    e = echo(0.0, (0.0, 0.0), 0.0, 2.0)
    arcs = Arcs([e, e], HALF)
    inside, beyond = arcs.nearest(np.array([[3.0, 0.5], [0.0, 3.0]]))
    assert inside == pytest.approx(
        2 * np.array([math.cos(math.atan(0.5 / 3)), math.sin(math.atan(0.5 / 3))])
    )
    assert beyond == pytest.approx(2 * np.array([math.cos(HALF), math.sin(HALF)]))  # its end
    assert arc_distance((2.5, 0.0), e, HALF) == pytest.approx(0.5)
    assert arc_distance((0.0, -3.0), e, HALF) == pytest.approx(
        math.dist((0.0, -3.0), (2 * math.cos(HALF), -2 * math.sin(HALF)))
    )


def test_a_static_point_explains_echoes_heard_off_axis() -> None:
    target = (3.0, 4.0)
    heard = [
        of_point(0.0, (0.0, 0.0), target, math.radians(10)),
        of_point(0.5, (1.0, 0.0), target, math.radians(-8)),
        of_point(1.0, (2.0, 0.5), target, math.radians(4)),
        of_point(1.5, (4.5, 0.0), target, math.radians(-11)),
    ]
    point, distances = fit_point(heard, HALF)
    assert point == pytest.approx(target, abs=0.02)
    assert distances.max() < 0.02
    assert max(math.dist(e.point, target) for e in heard) > 0.5  # the axis points scatter


def test_a_wall_passed_by_explains_its_sliding_echoes_as_a_line() -> None:
    """Driving along a wall 1.5 m to the left: each echo comes from the foot beside the
    sensor, so the echoes slide with the robot; one line explains them, one point does not."""
    heard = [
        echo(t, (0.5 * t, 0.0), math.pi / 2 + math.radians(3 * (-1) ** i), 1.5)
        for i, t in enumerate(np.arange(0.0, 4.0, 0.5))
    ]
    line = fit_line(heard, HALF)
    assert line is not None and line.max() < 0.01
    assert fit_point(heard, HALF)[1].max() > 0.5
    facing = [echo(0.0, (0.0, 0.0), math.pi / 2, 1.5), echo(1.0, (0.0, 0.0), 0.0, 1.5)]
    assert fit_line(facing, HALF) is None  # no normal within both beams


def test_a_moving_point_is_followed() -> None:
    velocity = np.array([0.0, 0.8])

    def where(t: float) -> Point:
        return float(3.0 + velocity[0] * t), float(-2.0 + velocity[1] * t)

    heard = [
        of_point(t, (0.0, 0.0), where(t), math.radians(5 * (-1) ** i))
        for i, t in enumerate(np.arange(0.0, 3.0, 0.3))
    ]
    assert fit_point(heard, HALF)[1].max() > 0.3
    at, v = fit_motion(heard, HALF, fit_point(heard, HALF)[0])
    assert v == pytest.approx(velocity, abs=0.15)
    assert at == pytest.approx(where(heard[-1].t), abs=0.15)


def test_a_track_is_confirmed_after_two_echoes_over_0_4_s() -> None:
    """Two: one beam hears a thing once a ring turn (1.44 s), and an intruder is to be
    signalled within 2 s of being heard."""
    tracker = Tracker(HALF)
    target = (3.0, 1.0)
    tracker.add(of_point(0.0, (0.0, 0.0), target))
    assert tracker.update(0.1) == []
    tracker.add(of_point(0.3, (0.0, 0.0), target))
    assert tracker.update(0.35) == []  # two echoes, but over 0.3 s only
    tracker.add(of_point(0.45, (0.0, 0.0), target))
    (event,) = tracker.update(0.5)
    assert (event.t, event.kind) == (0.5, "obstacle")
    assert (event.x, event.y) == pytest.approx(target, abs=1e-6)
    assert event.detail == {"track": 1, "since": 0.0, "seen": 0.45, "echoes": 3, "speed": 0.0}


def test_two_echoes_a_ring_turn_apart_show_a_walker_coming_closer() -> None:
    tracker = Tracker(HALF)
    tracker.add(echo(0.0, (0.0, 0.0), 0.0, 3.0))
    tracker.add(echo(1.44, (0.0, 0.0), 0.0, 2.3))  # 0.7 m nearer along the same beam
    (event,) = tracker.update(1.5)
    assert event.kind == "intruder" and event.detail["echoes"] == 2
    assert event.detail["speed"] == pytest.approx(0.7 / 1.44, abs=0.05)


def test_a_confirmed_track_is_reported_every_second_until_it_dies() -> None:
    tracker = Tracker(HALF)
    for t in (0.0, 0.2, 0.4):
        tracker.add(of_point(t, (0.0, 0.0), (2.0, 0.0)))
    assert len(tracker.update(0.4)) == 1
    assert tracker.update(0.9) == []
    assert [e.t for e in tracker.update(1.4)] == [1.4]
    assert tracker.update(2.0) == []
    assert [e.t for e in tracker.update(2.4)] == [2.4]
    assert tracker.update(2.5) == [] and len(tracker.tracks) == 0  # unseen for 2.1 s


def test_echoes_far_apart_make_separate_tracks() -> None:
    tracker = Tracker(HALF)
    for t in (0.0, 0.2, 0.4):
        tracker.add(of_point(t, (0.0, 0.0), (2.0, 0.0)))
        tracker.add(of_point(t + 0.05, (0.0, 0.0), (0.0, 3.0)))
    events = tracker.update(0.5)
    assert sorted((e.detail["track"], e.kind) for e in events) == [(1, "obstacle"), (2, "obstacle")]


def test_a_post_heard_by_two_sensors_in_turn_is_one_obstacle() -> None:
    """Sensors 15 degrees apart both hear a post 3 m away: axis points 0.8 m apart."""
    tracker = Tracker(HALF)
    target = (3.0 * math.cos(math.radians(7)), 3.0 * math.sin(math.radians(7)))
    heard = []
    for k in range(6):
        heard.append(echo(1.44 * k, (0.0, 0.0), 0.0, 2.75))
        heard.append(echo(1.44 * k + 0.06, (0.0, 0.0), math.radians(15), 2.75))
    assert math.dist(heard[0].point, heard[1].point) > 0.7
    events = feed(tracker, iter(heard))
    assert events and {(e.detail["track"], e.kind) for e in events} == {(1, "obstacle")}
    assert math.dist((events[-1].x, events[-1].y), target) < 0.3


def test_someone_walking_past_the_ring_is_an_intruder() -> None:
    """Heard about once a second, by one sensor after another: from three echoes nothing
    static explains it (within the range noise: the arcs allow a slow walk, but it moves),
    and the fourth shows its speed."""
    events = feed(Tracker(HALF), ring(lambda t: (2.5, -2.0 + 0.8 * t), 0.0, 5.0))
    kinds = [e.kind for e in events]
    assert kinds == ["intruder", "intruder"]
    assert events[0].detail["echoes"] == 3
    assert {e.detail["track"] for e in events} == {1}
    last = events[-1]
    assert last.detail["speed"] > tracks.INTRUDER_SPEED
    seen = last.detail["seen"]
    assert (last.x, last.y) == pytest.approx((2.25, -2.0 + 0.8 * seen), abs=0.5)


def test_an_obstacle_that_starts_to_walk_becomes_an_intruder_at_once() -> None:
    def where(t: float) -> Point:
        return (2.0, 2.0) if t < 6.0 else (2.0 + 0.8 * (t - 6.0), 2.0 - 0.8 * (t - 6.0))

    events = feed(Tracker(HALF), ring(where, 0.0, 10.0))
    kinds = [e.kind for e in events]
    assert kinds[0] == "obstacle" and kinds[-1] == "intruder"
    change = kinds.index("intruder")
    assert set(kinds[change:]) == {"intruder"}  # it stays an intruder
    assert events[change].t - events[change - 1].t < tracks.REPORT_EVERY  # reported at once
    assert {e.detail["track"] for e in events} == {1}


def fired(where: Callable[[float], Point | None], t0: float, t1: float, radius: float = 0.25):
    """Every firing of a ring of 24 sonars at the origin in turn every 60 ms, and the echo
    of a round target at where(t) (None: gone) when it lies in the beam."""
    for i, t in enumerate(np.arange(t0, t1, 0.06)):
        axis = wrap(2 * math.pi * (i % 24) / 24)
        target = where(float(t))
        heard = None
        if target is not None:
            off = wrap(math.atan2(target[1], target[0]) - axis)
            if abs(off) <= HALF:
                heard = math.hypot(*target) - radius
        firing = tracks.Firing(float(t), (0.0, 0.0), axis, heard, 5.0)
        yield firing, None if heard is None else echo(float(t), (0.0, 0.0), axis, heard)


def judge(tracker: Tracker, heard, step: float = 0.24) -> list:
    events, pending, t = [], list(heard), None
    while pending:
        t = pending[0][0].t + step if t is None else t + step
        while pending and pending[0][0].t <= t:
            firing, e = pending.pop(0)
            tracker.fire(firing)
            if e is not None:
                tracker.add(e)
        events += tracker.update(t)
    return events


def test_a_walker_across_the_beams_at_a_steady_range_is_refuted_as_static_by_the_misses() -> None:
    """2.2 m from a standing ring, 0.35 m/s across the beams: heard by one sensor, then a
    turn later by the next, at the same range. The echoes fit a point in the two beams'
    overlap; the firings that heard nothing there do not."""

    def where(t: float) -> Point:
        bearing = math.radians(1.0) + 0.35 * t / 2.2
        return 2.2 * math.cos(bearing), 2.2 * math.sin(bearing)

    heard = list(fired(where, 0.0, 4.0))
    first = next(e.t for _, e in heard if e is not None)
    events = judge(Tracker(HALF), heard)
    intruders = [e for e in events if e.kind == "intruder"]
    assert intruders and intruders[0].t - first <= 2.0
    blind = judge(Tracker(HALF), [(f, e) for f, e in heard if e is not None])  # no misses known
    assert not [e for e in blind if e.kind == "intruder" and e.t - first <= 2.0]


def test_a_post_with_a_dropped_echo_is_no_intruder() -> None:
    """A post heard every turn by one sensor, one echo of its lost (a sonar drops 2 %)."""
    post = (2.0 * math.cos(0.01), 2.0 * math.sin(0.01))
    heard = list(fired(lambda t: post, 0.0, 12.0))
    dropped = [i for i, (_, e) in enumerate(heard) if e is not None][4]
    f, _ = heard[dropped]
    heard[dropped] = (tracks.Firing(f.t, f.origin, f.axis, None, f.max_range), None)
    events = judge(Tracker(HALF), heard)
    assert events and {e.kind for e in events} == {"obstacle"}
