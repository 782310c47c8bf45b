"""The composite local model (docs/design.md §3.6): matching readings by Mahalanobis distance,
Kalman updates, the confidence rules, new segments from the pool, forgetting and fusion;
and its interface procedures and events."""

from __future__ import annotations

import math

import numpy as np
import pytest

from ronde.angles import wrap
from ronde.perception import detection, queries, walls
from ronde.perception.lines import Line
from ronde.perception.model import (
    FOCUS,
    GATE_1D,
    SUPPORT,
    CompositeModel,
    Primitive,
    Support,
)
from ronde.places.model import Door, Place, PlaceNetwork, Route

from perception_scenes import ROBOT, drive, firings, readings, wall, window_of


def heard_along_a_wall(turns: float = 4.0, noise: float = 0.0, seed: int = 0):
    window = window_of(drive(n=int(turns * 1.44 / 0.08) + 2))
    heard = firings(window, wall(0.0), until=turns * 1.44)
    rng = np.random.default_rng(seed)
    return window, readings(window, heard, noise * rng.standard_normal(len(heard)))


def primitive(
    a: tuple[float, float],
    b: tuple[float, float],
    confidence: int = 5,
    explained: str | None = None,
) -> Primitive:
    pa, pb = np.array(a), np.array(b)
    d = (pb - pa) / np.linalg.norm(pb - pa)
    line = Line(
        c=(pa + pb) / 2,
        rho=0.0,
        alpha=math.atan2(d[1], d[0]) - math.pi / 2,
        C=np.diag([1e-4, 1e-4]),
    )
    half = float(np.linalg.norm(pb - pa)) / 2
    return Primitive(
        1,
        line,
        -half,
        half,
        confidence=confidence,
        new=False,
        explained=explained,
    )


def test_two_readings_of_one_sensor_make_a_segment_that_later_ones_update() -> None:
    window, heard = heard_along_a_wall()
    model = CompositeModel(ROBOT)
    assert model.observe(heard[0]) is None and model.pool == [heard[0]]
    model.observe(heard[1])
    (p,) = model.pair(heard[1].t, window)
    assert p.new and p.confidence == 1 and model.pool == []
    C_before = p.line.C.copy()
    for reading in heard[2:]:
        assert model.observe(reading) is p  # within the 1-D gate: matched, updated
    assert p.line.C[0, 0] < C_before[0, 0] and p.line.C[1, 1] < C_before[1, 1]
    assert math.degrees(p.line.alpha) == pytest.approx(90.0, abs=0.05)
    assert p.line.distance(np.array([3.0, 2.0])) == pytest.approx(0.0, abs=1e-3)
    assert p.s1 - p.s0 > 1.5  # lengthened to the feet


def test_a_reading_far_outside_the_gate_is_not_matched() -> None:
    window, heard = heard_along_a_wall()
    model = CompositeModel(ROBOT)
    model.observe(heard[0])
    model.observe(heard[1])
    (p,) = model.pair(heard[1].t, window)
    for reading in heard[2:4]:
        model.observe(reading)
    off = heard[4]
    H = np.array([1.0, -float(p.line.t @ (off.s - p.line.c))])
    sigma = math.sqrt(float(H @ p.line.C @ H) + ROBOT.sonar_sigma**2)
    shifted = type(off)(**{**off.__dict__, "range": off.range + 1.1 * math.sqrt(GATE_1D) * sigma})
    assert model.match(shifted) is None
    nearly = type(off)(**{**off.__dict__, "range": off.range + 0.9 * math.sqrt(GATE_1D) * sigma})
    assert model.match(nearly)[0] is p


def test_confidence_follows_the_cycle_rule() -> None:
    """Each ring turn: every segment -1, each matched +2 up to 5, those at 0 removed, new
    ones at 1 (§3.8, docs/design.md §3.6)."""
    model = CompositeModel(ROBOT)
    p = primitive((0.0, 2.0), (3.0, 2.0), confidence=1)
    p.new = True
    model.primitives = [p]
    here = np.array([1.5, 0.0])
    model.end_cycle(here)
    assert p.confidence == 1 and not p.new  # created during the cycle
    seen = []
    for _ in range(6):
        p.matched = True
        model.end_cycle(here)
        seen.append(p.confidence)
    assert seen == [2, 3, 4, 5, 5, 5]
    gone = []
    for _ in range(5):
        model.end_cycle(here)
        gone.append(p.confidence)
    assert gone == [4, 3, 2, 1, 0] and model.primitives == []


def test_segments_out_of_focus_are_forgotten_and_duplicates_fused() -> None:
    model = CompositeModel(ROBOT)
    far = primitive((FOCUS + 1.0, 0.0), (FOCUS + 1.0, 2.0))
    a = primitive((0.0, 2.0), (2.0, 2.0), confidence=3)
    b = primitive((1.5, 2.002), (4.0, 2.002), confidence=4)
    b.id = 2
    far.id = 3
    model.primitives = [far, a, b]
    model.end_cycle(np.array([0.0, 0.0]))
    (fused,) = model.primitives
    assert fused.id == 1 and fused.confidence == 3  # both decayed by one, the larger kept
    assert fused.s1 - fused.s0 == pytest.approx(4.0, abs=0.01)


def test_the_model_is_carried_along_with_the_estimates_error() -> None:
    """Prediction adds the static noise per second and the estimate's gained error as a
    rigid motion about the robot: a heading error turns the wall about the robot, moving
    it by 2 m per rad at its reference point 2 m to the robot's side (and not at all
    straight ahead of the robot)."""
    model = CompositeModel(ROBOT)
    p = primitive((-1.0, 3.0), (1.0, 3.0))
    model.primitives = [p]
    model.predict(0.0, np.array([2.0, 0.0]), np.zeros((3, 3)))
    before = p.line.C.copy()
    model.predict(1.0, np.array([2.0, 0.0]), np.diag([0.0, 0.0, 1e-4]))
    grown = p.line.C - before
    assert grown[0, 0] == pytest.approx(1e-6 + 4e-4, rel=1e-6)
    assert grown[1, 1] == pytest.approx(math.radians(0.05) ** 2 + 1e-4, rel=1e-6)


def test_the_model_moves_with_a_correction_of_the_estimate() -> None:
    """A correction turning the estimate 0.1 rad about the robot and moving it 0.2 m east:
    a segment keeps its place relative to the robot (its range and bearing from the robot
    as before), its covariance and extent unchanged."""
    model = CompositeModel(ROBOT)
    p = primitive((-1.0, 3.0), (1.0, 3.0))
    model.primitives = [p]
    before, after = np.array([0.0, 1.0, 0.3]), np.array([0.2, 1.0, 0.4])
    ends = [e - before[:2] for e in p.segment.ends]
    C, s0, s1 = p.line.C.copy(), p.s0, p.s1
    model.move(before, after)
    c, s = math.cos(0.1), math.sin(0.1)
    turned = [np.array([c * e[0] - s * e[1], s * e[0] + c * e[1]]) for e in ends]
    for moved, expected in zip(p.segment.ends, turned, strict=True):
        assert moved - after[:2] == pytest.approx(expected, abs=1e-12)
    assert np.array_equal(p.line.C, C) and (p.s0, p.s1) == (s0, s1)


def test_where_readings_fell_is_carried_by_every_motion_when_read() -> None:
    """The feet of a segment's readings, moved only when read, are the ones moved at each
    correction in turn, bit for bit: readings added between corrections are moved by the
    later ones alone, and the oldest go once SUPPORT are kept."""
    model = CompositeModel(ROBOT)
    p = primitive((-1.0, 3.0), (1.0, 3.0))
    model.primitives = [p]
    rng = np.random.default_rng(0)
    reference: list[Support] = []
    X = np.array([0.0, 1.0, 0.3])
    for k in range(12):
        for j in range(3):
            u = Support(float(3 * k + j), (float(rng.uniform(-2, 2)), 3.0), j)
            p.add_support(u)
            reference = [*reference, u][-SUPPORT:]
        after = X + rng.normal(0.0, [0.05, 0.05, 0.02])
        model.move(X, after)
        dtheta = wrap(float(after[2] - X[2]))
        c, s = math.cos(dtheta), math.sin(dtheta)
        (px, py), (tx, ty) = X[:2].tolist(), after[:2].tolist()
        reference = [
            Support(
                u.t,
                (
                    tx + c * (u.foot[0] - px) - s * (u.foot[1] - py),
                    ty + s * (u.foot[0] - px) + c * (u.foot[1] - py),
                ),
                u.sensor,
            )
            for u in reference
        ]
        X = after
        if k % 4 == 3:  # read now and then, between corrections
            assert list(p.support) == reference
    assert list(p.support) == reference


def test_free_distance_is_what_the_body_can_drive_before_a_segment() -> None:
    box = primitive((3.0, -0.3), (3.0, 0.3))
    beside = primitive((1.0, 0.6), (5.0, 0.6))  # parallel, outside the 0.8 m corridor
    weak = primitive((1.0, -0.1), (1.0, 0.1), confidence=1)
    found = queries.free_distance([box, beside, weak], (0.0, 0.0, 0.0), width=0.8, reach=5.0)
    assert found.distance == pytest.approx(3.0) and found.blocked_by == box.id
    edge = primitive((2.0, 0.35), (2.0, 1.0))  # only its end enters the corridor
    assert queries.free_distance([edge], (0.0, 0.0, 0.0), 0.8, 5.0).distance == pytest.approx(2.0)
    assert queries.free_distance([beside], (0.0, 0.0, 0.0), 0.8, 5.0).distance == 5.0
    turned = queries.free_distance([box], (3.0, -2.0, math.pi / 2), 0.8, 5.0)
    assert turned.distance == pytest.approx(1.7)  # along the box's side, up to its end


def test_segments_near_a_point_nearest_first() -> None:
    a = primitive((0.0, 1.0), (2.0, 1.0))
    b = primitive((0.0, 0.5), (2.0, 0.5))
    b.id = 2
    found = queries.segments_near([a, b], (1.0, 0.0), radius=1.2)
    assert [p.id for p in found] == [2, 1]
    assert queries.segments_near([a, b], (1.0, 0.0), radius=0.4) == []


def test_an_unexplained_segment_across_the_route_ahead_blocks_it() -> None:
    box = primitive((4.0, -0.5), (4.0, 0.5))
    wall_side = primitive((0.0, 1.5), (8.0, 1.5), explained="wall:0.0")
    path = [(0.0, 0.0), (2.0, 0.0), (6.0, 0.0)]
    found = detection.route_blocked([box, wall_side], path, width=0.8, ahead=5.0)
    assert found is not None and found.primitive == box.id
    assert (found.x, found.y, found.along) == pytest.approx((4.0, 0.0, 4.0))
    assert detection.route_blocked([box], path, 0.8, ahead=3.5) is None
    box.explained = "wall:1.0"
    assert detection.route_blocked([box], path, 0.8, ahead=5.0) is None


def test_routes_of_the_map_blocked_are_reported_once_each() -> None:
    """A box across the route a-b (and not the route a-c beside it): reported once with
    the route, the segment and how far along; again only once the model has lost it."""
    network = PlaceNetwork(
        name="r",
        places={"a": Place(x=0.0, y=0.0), "b": Place(x=6.0, y=0.0), "c": Place(x=0.0, y=5.0)},
        routes=[Route(from_="a", to="b"), Route(from_="a", to="c")],
    )
    watch = detection.RouteWatch(network, width=0.8)
    box = primitive((4.0, -0.5), (4.0, 0.5))
    (event,) = watch.update([box], now=1.0)
    assert event.kind == "route-blocked" and event.detail["route"] == ["a", "b"]
    assert event.detail["segment"] == box.id and event.detail["along"] == pytest.approx(4.0)
    assert (event.x, event.y) == pytest.approx((4.0, 0.0))
    assert watch.update([box], now=2.0) == []
    assert watch.update([], now=3.0) == []
    assert len(watch.update([box], now=4.0)) == 1


def test_a_door_heard_closed_where_the_map_says_open_is_reported_once() -> None:
    """Reported with the route through it (here one ending on the door)."""
    network = PlaceNetwork(
        name="d",
        places={"p": Place(x=1.8, y=0.0), "door": Place(x=1.8, y=2.0)},
        routes=[Route(from_="p", to="door")],
        doors={"d1": Door(segment=((1.0, 2.0), (2.6, 2.0)), open=True)},
    )
    watch = detection.DoorWatch(walls.surfaces(network), network)
    p = primitive((0.5, 2.0), (3.0, 2.0), confidence=3)
    for t, x in [(1.0, 0.7), (2.0, 1.5), (3.0, 2.1)]:
        p.add_support(Support(t, (x, 2.0), 6))
    C = np.diag([1e-4, 1e-4, 1e-5])
    (event,) = watch.update([p], np.array([1.8, 0.5]), C, now=3.5)
    assert event.kind == "door-closed" and event.detail["door"] == "d1"
    assert event.detail["route"] == ["p", "door"]
    assert watch.update([p], np.array([1.8, 0.5]), C, now=4.0) == []
    assert watch.update([], np.array([1.8, 0.5]), C, now=5.0) == []
    assert len(watch.update([p], np.array([1.8, 0.5]), C, now=5.5)) == 1  # lost, then seen again
    p = primitive((0.5, 2.0), (3.0, 2.0), confidence=3)
    for t, x in [(1.0, 0.7), (2.0, 1.1)]:  # by a jamb
        p.add_support(Support(t, (x, 2.0), 6))
    assert detection.closed_doors([p], watch.doors, np.array([1.8, 0.5]), C, now=3.0) == {}


def test_all_surfaces_at_once_agree_with_each_surface_alone() -> None:
    """The stacked surfaces' overlaps and Mahalanobis distances equal `overlap` and
    `mahalanobis` of each surface, and `explaining` picks what the loop over them picks."""
    network = PlaceNetwork(
        name="s",
        places={"a": Place(x=1.0, y=1.0)},
        walls=[
            [(0.0, 0.0), (6.0, 0.0), (6.0, 4.0), (0.0, 4.0), (0.0, 0.0)],
            [(3.0, 0.0), (3.0, 1.5)],
        ],
        doors={"d": Door(segment=((3.0, 1.5), (3.0, 2.5)), open=False)},
    )
    found = walls.surfaces(network)
    stacked = walls.Surfaces(found)
    rng = np.random.default_rng(2)
    explained = 0
    for _ in range(200):
        a = rng.uniform([-0.5, -0.5], [6.5, 4.5])
        b = a + rng.normal(size=2)
        if rng.random() < 0.5:  # near a surface, nearly along it
            ends = found[int(rng.integers(len(found)))].segment.ends
            a, b = (e + rng.normal(size=2) * 0.05 for e in ends)
        segment = primitive(tuple(a), tuple(b)).segment
        J = rng.normal(size=(2, 2)) * 0.05
        C = J @ J.T + walls.POSE_FLOOR
        alone = [walls.overlap(segment, s) for s in found]
        assert stacked.overlap(segment) == pytest.approx(alone, abs=1e-12)
        alone = [walls.mahalanobis(segment, C, s) for s in found]
        assert stacked.mahalanobis(segment, C) == pytest.approx(alone, rel=1e-9, abs=1e-9)
        best, best_overlap = None, 0.0
        for s in found:
            if (
                walls.overlap(segment, s) > best_overlap
                and walls.mahalanobis(segment, C, s) <= walls.GATE_2D_99
            ):
                best, best_overlap = s, walls.overlap(segment, s)
        assert walls.explaining(segment, C, stacked) is best
        explained += best is not None
    assert explained > 50
