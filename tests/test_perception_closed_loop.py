"""Perception in the closed loop (ronde.closed_loop): the real sim, vehicle and perception
cores and the supervisor's route follower in one process. Localization from the walls of
buildings without beacons, its consistency by Monte Carlo over the first seeds, the NIS of
each correction kind, and stopping short of a box across the corridor and of a closed door."""

from __future__ import annotations

import functools
import math
from pathlib import Path
from statistics import NormalDist

import msgspec
import numpy as np
import pytest

from ronde import wire
from ronde.calibrate import calibrate
from ronde.calibration import Calibration
from ronde.closed_loop import ClosedLoop, rms, without_beacons
from ronde.demo import DEMO_BUILDING
from ronde.perception.corrections import GATES
from ronde.perception.perceiver import Settings
from ronde.places.load import load_network
from ronde.places.model import PlaceNetwork
from ronde.robot import RobotConfig
from ronde.sim.core import SimConfig
from ronde.sim.script import Box, BoxEvent, DoorEvent, WorldScript

pytestmark = pytest.mark.timeout(900)  # the 50-seed Monte Carlo takes about 80 s alone
DEMO = load_network(DEMO_BUILDING)
MUSEUM = load_network(Path(__file__).parent / "data" / "places" / "museum.yaml")
NO_BEACONS = SimConfig(beacons_on=False)
FRONT = 0.9  # m from the wheel axis to the body's front
DEMO_ROUND = [
    "corridor-4",
    "corridor-3",
    "corridor-2",
    "corridor-1",
    "corridor-2",
    "robotics-door",
    "lab-robotics",
    "lab-vision",
    "vision-door",
    "corridor-3",
    "corridor-4",
    "dock",
]
MUSEUM_ROUND = [
    "hall-east",
    "corridor-w",
    "corridor-mid",
    "office",
    "corridor-mid",
    "corridor-e",
    "east-door",
    "east-room",
    "east-door",
    "corridor-e",
    "corridor-mid",
    "corridor-w",
    "hall-east",
    "hall-north",
    "gallery-door",
    "gallery",
    "gallery-door",
    "hall-north",
    "entrance",
]
ROUNDS = {
    "demo": (DEMO, (28.5, 7.5, 0.0), DEMO_ROUND),
    "museum": (MUSEUM, (5.0, 3.0, 0.0), MUSEUM_ROUND),
}


@functools.cache
def calibrated(seed: int) -> Calibration:
    """Robot `seed` measured by `ronde calibrate`'s own code (240 m straight and 20 turns),
    its rates covering what that leaves over 10 m between two fixes from the walls."""
    return calibrate(RobotConfig(), seed, distance=240.0, turns=20.0, horizon=10.0).calibration()


def patrol(
    building: str,
    seed: int,
    until: float,
    walls: bool = True,
    script: WorldScript | None = None,
) -> ClosedLoop:
    """Robot `seed`, calibrated, on the building's round from its start, beacons gone, run
    to sim time `until`."""
    network, start, names = ROUNDS[building]
    loop = ClosedLoop(
        network,
        start,
        seed=seed,
        sim=NO_BEACONS,
        map=without_beacons(network),
        settings=Settings(walls=walls),
        script=script,
        calibration=calibrated(seed),
    )
    loop.drive([(network.places[n].x, network.places[n].y) for n in names])
    loop.run(until)
    return loop


def chi2_quantile(p: float, dof: int) -> float:
    """Wilson-Hilferty: within 0.1 % of the chi-square quantile for dof >= 30."""
    z = NormalDist().inv_cdf(p)
    return dof * (1 - 2 / (9 * dof) + z * math.sqrt(2 / (9 * dof))) ** 3


@pytest.mark.parametrize("building", ["demo", "museum"])
def test_walls_alone_keep_the_estimate_within_centimetres(building: str) -> None:
    """Three seeds of 150 s of the round, beacons gone: rms <= 5 cm and max <= 15 cm from the
    walls (issue 8's targets), where odometry alone on the same seeds drifts five times
    further and more."""
    for seed in range(3):
        walls = patrol(building, seed, 150.0).record
        alone = patrol(building, seed, 150.0, walls=False).record
        e, drift = walls.errors(), alone.errors()
        position, drifted = np.hypot(*e[:, :2].T), np.hypot(*drift[:, :2].T)
        assert rms(position) <= 0.05 and position.max() <= 0.15, (
            seed,
            rms(position),
            position.max(),
        )
        assert rms(drifted) > 5 * rms(position)
        assert walls.contacts == [] and walls.refused == 0


SEEDS = 50
SPAN = 100.0
INSTANTS = np.arange(20.0, SPAN + 1e-9, 10.0)


@pytest.fixture(scope="module")
def monte_carlo() -> list[ClosedLoop]:
    return [patrol("demo", seed, SPAN) for seed in range(SEEDS)]


def test_the_walls_keep_the_estimate_consistent(monte_carlo: list[ClosedLoop]) -> None:
    """NEES = e^T C^-1 e over the first 50 seeds of the demo round without beacons, averaged
    over the seeds at every 10 s from 20 s: each ANEES within the two-sided chi-square
    bounds of 3 x 50 degrees of freedom at 0.05 / 18 per side (Bonferroni over the 9
    instants), so a consistent filter passes with probability at least 95 % whatever the
    instants' correlation."""
    nees = []
    for loop in monte_carlo:
        t = np.array(loop.record.t)
        picked = [int(np.argmin(np.abs(t - instant))) for instant in INSTANTS]
        e = loop.record.errors()
        nees.append([float(e[i] @ np.linalg.solve(loop.record.cov[i], e[i])) for i in picked])
    anees = np.mean(nees, axis=0)
    alpha = 0.05 / (2 * len(INSTANTS))
    low, high = chi2_quantile(alpha, 3 * SEEDS) / SEEDS, chi2_quantile(1 - alpha, 3 * SEEDS) / SEEDS
    print(f"ANEES at {INSTANTS.tolist()}: {np.round(anees, 2).tolist()}")
    print(f"bounds [{low:.2f}, {high:.2f}]")
    assert np.all((anees >= low) & (anees <= high))


@pytest.mark.parametrize("kind", ["wall", "wall-range"])
def test_the_nis_of_each_wall_correction_lies_in_its_band(
    monte_carlo: list[ClosedLoop], kind: str
) -> None:
    """Innovations of a consistent filter are independent chi-square variables of the
    observation's dimension k: the mean NIS of the n accepted ones (the 99.9 % gate
    truncates that mean by under 1.5 %) within k +- 3.29 sqrt(2 k / n), a 99.9 % band; and
    the gate refuses few (under 2 %, it refuses 0.1 % of a consistent filter's)."""
    tested = [c for loop in monte_carlo for c in loop.record.corrections if c.kind == kind]
    gated = [c for c in tested if c.reason != "no uncertainty to correct"]
    accepted = np.array([c.nis for c in gated if c.accepted])
    k = 2 if kind == "wall" else 1
    half = 3.29 * math.sqrt(2 * k / len(accepted))
    print(f"{kind}: {len(accepted)} accepted of {len(gated)}, mean NIS {accepted.mean():.3f}")
    assert len(accepted) > 200
    assert k - half <= accepted.mean() <= k + half
    assert len(accepted) >= 0.98 * len(gated)
    assert all(c.nis <= GATES[k] for c in gated if c.accepted)


@pytest.mark.parametrize("form", ["range-bearing", "bearing", "range"])
def test_the_nis_of_each_beacon_form_lies_in_its_band(form: str) -> None:
    """The demo's beacons, walls unused: the sensor's range and bearing, either alone. The
    sim puts each beacon exactly where the map says, so perception is told so (sigma 0):
    with the map's 2 cm a beacon's position error would count in every S, halving the NIS."""
    network, start, names = ROUNDS["demo"]
    exact = {name: msgspec.structs.replace(b, sigma=0.0) for name, b in network.beacons.items()}
    told = msgspec.structs.replace(network, beacons=exact)
    accepted = []
    for seed in range(3):
        loop = ClosedLoop(
            network,
            start,
            seed=seed,
            map=told,
            settings=Settings(walls=False, beacon_form=form),
            calibration=calibrated(seed),
        )
        loop.drive([(network.places[n].x, network.places[n].y) for n in names])
        accepted += [c.nis for c in loop.run(60.0).corrections if c.accepted]
    k = 2 if form == "range-bearing" else 1
    half = 3.29 * math.sqrt(2 * k / len(accepted))
    print(f"{form}: {len(accepted)} accepted, mean NIS {np.mean(accepted):.3f}")
    assert len(accepted) > 500
    assert k - half <= np.mean(accepted) <= k + half


def guarded(
    network: PlaceNetwork, start, names: list[str], script: WorldScript, seed: int
) -> ClosedLoop:
    loop = ClosedLoop(
        network,
        start,
        seed=seed,
        sim=NO_BEACONS,
        map=without_beacons(network),
        script=script,
        guard=3.0,
        calibration=calibrated(seed),
    )
    loop.drive([(network.places[n].x, network.places[n].y) for n in names])
    loop.run(60.0)
    return loop


@pytest.mark.parametrize("seed", range(4))
def test_a_box_across_the_corridor_stops_the_robot_short(seed: int) -> None:
    """A trolley across the demo corridor, heard head-on: the route is reported blocked and
    the robot stops a metre or more short of it, touching nothing."""
    box = WorldScript(events=(BoxEvent(at=0.0, box=Box(x=22.0, y=7.5, width=0.6, height=2.2)),))
    loop = guarded(
        DEMO, (28.5, 7.5, math.pi), ["corridor-4", "corridor-3", "corridor-2"], box, seed
    )
    assert loop.stopped is not None and loop.stopped.kind in ("route-blocked", "free-distance")
    if loop.stopped.kind == "route-blocked":
        assert loop.stopped.x == pytest.approx(22.3, abs=0.15)
    front = loop.record.truth[-1][0] - FRONT  # facing west
    assert front - 22.3 >= 0.8
    assert loop.record.contacts == []


@pytest.mark.parametrize(
    "building, door, start, names",
    [
        ("demo", "d-vision", (26.25, 7.5, math.pi), ["corridor-3", "vision-door", "lab-vision"]),
        ("museum", "d-office", (12.0, 4.0, 0.0), ["corridor-mid", "office"]),
    ],
)
def test_a_door_closed_on_the_route_is_reported_and_stops_the_robot(
    building: str, door: str, start, names
) -> None:
    network = ROUNDS[building][0]
    closed = WorldScript(events=(DoorEvent(at=0.0, door=door, open=False),))
    for seed in range(2):
        loop = guarded(network, start, names, closed, seed)
        assert loop.stopped is not None and loop.stopped.kind == "door-closed"
        assert loop.stopped.detail["door"] == door
        assert loop.record.contacts == []
        assert [e.kind for e in loop.record.events if e.kind == "intruder"] == []


def test_the_model_goes_on_the_wire_whole() -> None:
    """perception/model after 30 s of the round: every segment, the walls beside the corridor
    among them explained by their map pieces, read back exactly from its JSON."""
    loop = patrol("demo", 0, 30.0)
    message = loop.perceiver.model_message()
    payload = wire.encode(message)
    assert len(payload) < wire.MAX_PAYLOAD
    back = wire.decode(payload, wire.PerceptionModel)
    assert back == message and len(back.segments) == len(loop.perceiver.model.primitives)
    explained = {s.explained for s in back.segments if s.confidence >= 3}
    assert explained & {"wall:9.0", "wall:10.0", "wall:11.0", "wall:2.0", "wall:3.0", "wall:4.0"}
    assert wire.topic_type("ronde/r1/perception/model") is wire.PerceptionModel


def test_a_cycles_model_made_later_is_the_model_of_that_cycle() -> None:
    """The node makes a cycle's wire message only when it sends it or a query needs it,
    from the view frozen at that cycle: made after the model has gone on for 10 s more, it
    is still, field for field, the message the model gave at that cycle."""
    loop = patrol("demo", 0, 20.0)
    view, then = loop.perceiver.view(), loop.perceiver.model_message()
    loop.run(30.0)
    assert view.message() == then and loop.perceiver.model_message() != then
