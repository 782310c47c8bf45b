"""Corrections that take effect late: perception's window holds what the hosted vehicle will
hold once it has applied every correction made, whether the lag is the cadence or longer
(the next batch's estimates come before the vehicle has applied the last corrections)."""

from __future__ import annotations

import json

import numpy as np
import pytest

from ronde import wire
from ronde.perception import beacons
from ronde.perception.perceiver import Perceiver
from ronde.places.model import Beacon, Place, PlaceNetwork
from ronde.robot import RobotConfig
from ronde.vehicle import protocol
from ronde.vehicle.core import VehicleCore
from ronde.vehicle.hosted import HostedVehicle

ROBOT = RobotConfig()
EVERY = ROBOT.report_every
TICK = 0.08
TICKS = 60  # within the hosted vehicle's history, so that every estimate can be compared
ARENA = PlaceNetwork(
    name="arena",
    places={"centre": Place(x=10.0, y=10.0)},
    walls=[[(0.0, 0.0), (20.0, 0.0), (20.0, 20.0), (0.0, 20.0), (0.0, 0.0)]],
    beacons={"b1": Beacon(x=6.0, y=7.0), "b2": Beacon(x=14.0, y=7.0), "b3": Beacon(x=10.0, y=15.0)},
)
START = "ResetPos [8.0, 9.0, 0.3], " + json.dumps(
    [[4e-3, 0.0, 0.0], [0.0, 4e-3, 0.0], [0.0, 0.0, 1e-3]]
)
REFUSED = "CorrectPos [1, 1, 1], [[2, 0, 0], [0, 2, 0], [0, 0, 2]]"  # C - K C = -C
OFF = np.array([0.04, -0.03, 0.01])  # the truth, from the vehicle's estimate of the instant


def _encoders(tick: int) -> wire.Encoders:
    """A robot driving on an arc: the right wheel faster."""
    return wire.Encoders(t=tick * TICK, left=37 * tick, right=45 * tick + tick * tick // 7)


def _sightings(t: float, truth: np.ndarray) -> wire.BeaconBatch:
    seen = []
    for name, landmark in ARENA.beacons.items():
        distance, bearing = beacons.predict(truth, landmark).z.tolist()
        seen.append(wire.BeaconSighting(beacon=name, range=distance, bearing=bearing))
    return wire.BeaconBatch(t=t, sightings=seen)


def _run(
    lag: int, spoilt: int | None = None
) -> tuple[HostedVehicle, Perceiver, dict[int, tuple[np.ndarray, np.ndarray]]]:
    """The hosted vehicle and perception in lockstep, perception every EVERY ticks with
    its corrections taking effect `lag` ticks later; the window's current estimate on each
    batch, before that batch's corrections. On tick `spoilt`, the first correction is one
    the vehicle refuses."""
    vehicle = HostedVehicle(VehicleCore(ROBOT))
    vehicle.step(0, _encoders(0))
    assert vehicle.command(START).ok
    perceiver = Perceiver(ARENA, ROBOT)
    held: dict[int, tuple[np.ndarray, np.ndarray]] = {}
    last = 0
    for tick in range(1, TICKS + 1):
        vehicle.step(tick, _encoders(tick))
        if tick % EVERY:
            continue
        for reply in vehicle.take_replies("perception"):
            perceiver.on_correction(reply)
        for k in range(last + 1, tick + 1):
            pose = vehicle.pose(k)
            assert pose is not None
            perceiver.on_pose(pose)
        last = tick
        held[tick] = perceiver.window.now
        now = vehicle.pose(tick)
        assert now is not None
        truth = np.array([now.x, now.y, now.theta]) + OFF
        tested = perceiver.on_beacons(_sightings(now.t, truth))
        texts = [
            protocol.correct_pos(c.pose.Y.tolist(), c.pose.K.tolist())
            for c in tested
            if c.accepted and c.pose is not None
        ]
        assert texts or spoilt is not None  # every batch corrects the estimate
        if tick == spoilt:
            texts[0] = REFUSED
        vehicle.schedule("perception", tick, lag, texts)
    return vehicle, perceiver, held


@pytest.mark.parametrize("lag", [EVERY, 2 * EVERY, 3 * EVERY])
def test_the_window_holds_the_estimate_the_vehicle_will_hold(lag: int) -> None:
    """The vehicle's estimate of a batch's tick, once it has applied every correction made
    before it, is the one the window held on that batch (to rounding); the window never
    restarted after its first estimate, so no correction was lost on the way."""
    vehicle, perceiver, held = _run(lag)
    assert perceiver.window.restarts == 1
    compared = 0
    for tick, (X, C) in held.items():
        if tick + lag > TICKS:  # the corrections made before it have not all landed
            continue
        pose = vehicle.pose(tick)
        assert pose is not None
        assert np.abs(np.array([pose.x, pose.y, pose.theta]) - X).max() < 1e-9
        assert np.abs(np.array(pose.cov) - C).max() < 1e-9 * np.abs(C).max()
        compared += 1
    assert compared >= TICKS // EVERY - 3


def test_a_refused_correction_restarts_the_window_at_most_twice() -> None:
    """A correction the vehicle refused (and with it the rest of its batch, made for the
    covariance it would have left): the estimates that come without it restart the
    window; it makes no correction until those made before have landed, and estimates
    moved by them would restart it again; from then on the corrections are held as before
    (without the wait, each restart would be followed by another, for ever)."""
    lag = 2 * EVERY
    vehicle, perceiver, held = _run(lag, spoilt=30)
    assert 2 <= perceiver.window.restarts <= 3
    after = [tick for tick in held if 30 + 2 * lag + EVERY <= tick <= TICKS - lag]
    assert after
    for tick in after:
        pose = vehicle.pose(tick)
        assert pose is not None
        assert np.abs(np.array([pose.x, pose.y, pose.theta]) - held[tick][0]).max() < 1e-9


def test_an_answer_no_correction_gives_is_left_alone() -> None:
    """Figures no outstanding correction gives (the answer to one made before the window
    restarted) answer nothing."""
    _, perceiver, _ = _run(2 * EVERY)
    window = perceiver.window
    outstanding = [len(u.expected) for u in window.unanswered]
    assert len(outstanding) == 2  # the last two batches' corrections
    X, C = window.now
    stale = wire.Reply(
        ok=True, command="CorrectPos", x=X[0] + 1.0, y=X[1], theta=X[2], cov=C.tolist()
    )
    perceiver.on_correction(stale)
    assert [len(u.expected) for u in window.unanswered] == outstanding
