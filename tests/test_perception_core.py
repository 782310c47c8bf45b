"""The perception core: its pose history and input checks, and closed loops with the real
sim and vehicle cores: corrections on a 60 m loop, intruders, boxes and a closed door."""

from __future__ import annotations

import math

import msgspec
import numpy as np
import pytest

from ronde import wire
from ronde.demo import DEMO_BUILDING
from ronde.perception.core import PerceptionCore, check_beacons, check_pose, check_sonar
from ronde.places.load import load_network
from ronde.places.model import Beacon, Place, PlaceNetwork
from ronde.robot import RobotConfig
from ronde.sim.core import SimCore
from ronde.sim.script import Box, BoxEvent, DoorEvent, Intruder, IntruderEvent, WorldScript
from ronde.vehicle.core import VehicleCore

ROBOT = RobotConfig()
ARENA = PlaceNetwork(
    name="arena",
    places={"centre": Place(x=10.0, y=10.0)},
    walls=[[(0.0, 0.0), (20.0, 0.0), (20.0, 20.0), (0.0, 20.0), (0.0, 0.0)]],
    beacons={
        "b1": Beacon(x=4.0, y=4.0),
        "b2": Beacon(x=16.0, y=4.0),
        "b3": Beacon(x=10.0, y=16.0),
    },
)
CENTRE = (10.0, 10.0, 0.0)
COV = [[0.01, 0.0, 0.0], [0.0, 0.01, 0.0], [0.0, 0.0, 0.001]]


def pose(t: float, x: float = 1.0, v_s: float = 0.0, v_theta: float = 0.0, cov=COV) -> wire.Pose:
    return wire.Pose(
        t=t,
        x=x,
        y=2.0,
        theta=0.0,
        cov=cov,
        v_s=v_s,
        v_theta=v_theta,
        move_state="HOLD",
        turn_state="HOLD",
    )


class Loop:
    """The sim, vehicle and perception cores in one closed loop, a tick at a time."""

    def __init__(
        self,
        network: PlaceNetwork,
        start: tuple[float, float, float],
        seed: int = 0,
        corrections: bool = True,
        world: WorldScript | None = None,
    ) -> None:
        self.sim = SimCore(network, ROBOT, start=start, seed=seed)
        if world is not None:
            self.sim.schedule(world)
        self.vehicle = VehicleCore(ROBOT, pose=start)
        self.perception = PerceptionCore(network, ROBOT)
        self.corrections = corrections
        self.vehicle.step(self.sim.tick().encoders)
        self.events: list[wire.PerceptionEvent] = []
        self.world: list[wire.SimEvent] = []
        self.errors: list[float] = []
        self.sent = 0

    def tick(self) -> None:
        out = self.sim.tick()
        motors, estimate = self.vehicle.step(out.encoders)
        self.sim.set_motors(motors.left, motors.right)
        self.perception.on_pose(estimate)
        if self.corrections and out.beacons is not None:
            for text in self.perception.on_beacons(out.beacons):
                reply = self.vehicle.command(text)
                assert reply.ok, reply.error
                self.perception.on_correction(reply)
                self.sent += 1
        self.events += self.perception.on_sonar(out.sonar)
        self.world += out.events
        assert not [e for e in out.events if e.kind == "collision"]
        now = self.vehicle.pose
        self.errors.append(math.hypot(out.truth.x - now.x, out.truth.y - now.y))

    def do(self, command: str) -> None:
        """Run a move or turn to completion: three cycles in HOLD."""
        assert self.vehicle.command(command).ok
        profile = self.vehicle.move if command.startswith("m") else self.vehicle.turn
        settled = 0
        while settled < 3:
            self.tick()
            settled = settled + 1 if profile.state == "HOLD" else 0

    def wait(self, seconds: float) -> None:
        end = self.sim.t + seconds
        while self.sim.t < end - 1e-9:
            self.tick()

    def kinds(self) -> set[str]:
        return {e.kind for e in self.events}


def test_pose_at_carries_the_latest_estimate_forward() -> None:
    core = PerceptionCore(ARENA)
    assert core.pose_at(1.0) is None
    core.on_pose(pose(0.08, x=1.0, v_s=0.5))
    core.on_pose(pose(0.16, x=1.04, v_s=0.5))
    assert core.pose_at(0.0) is None
    X, C = core.pose_at(0.12)
    assert pytest.approx((1.02, 2.0, 0.0)) == X
    assert C.tolist() == COV
    assert core.pose_at(0.16)[0] == pytest.approx((1.04, 2.0, 0.0))
    core.on_pose(pose(0.16, x=1.05))  # the same instant again: replaced
    assert core.pose_at(0.16)[0][0] == 1.05 and len(core.poses) == 2
    core.on_pose(pose(0.08, x=7.0))  # back in time: a restarted vehicle
    assert [p.x for p in core.poses] == [7.0]


def test_turning_carries_the_heading_forward() -> None:
    core = PerceptionCore(ARENA)
    core.on_pose(pose(1.0, v_s=0.4, v_theta=0.5))
    X, _ = core.pose_at(1.2)
    assert X[2] == pytest.approx(0.1)
    assert X[:2] == pytest.approx((1.0 + 0.08 * math.cos(0.05), 2.0 + 0.08 * math.sin(0.05)))


def test_old_estimates_are_forgotten() -> None:
    core = PerceptionCore(ARENA)
    for k in range(100):
        core.on_pose(pose(0.08 * k))
    assert len(core.poses) < 30
    assert core.pose_at(0.08 * 99 - 2.0) is not None


def test_a_correction_replaces_the_latest_estimate() -> None:
    core = PerceptionCore(ARENA)
    core.on_pose(pose(0.5))
    core.on_correction(wire.Reply(ok=False, error="refused"))
    assert core.poses[-1] == pose(0.5)
    cov = [[0.001, 0.0, 0.0], [0.0, 0.002, 0.0], [0.0, 0.0, 0.0001]]
    reply = wire.Reply(ok=True, command="CorrectPos", x=1.1, y=2.2, theta=0.01, cov=cov)
    core.on_correction(reply)
    assert core.poses[-1] == msgspec.structs.replace(pose(0.5), x=1.1, y=2.2, theta=0.01, cov=cov)


@pytest.mark.parametrize(
    "bad",
    [
        pose(math.nan),
        pose(1.0, x=math.inf),
        pose(1.0, cov=[[1.0, 0.0], [0.0, 1.0]]),
        pose(1.0, cov=[[1.0, 0.0, 0.0], [0.0, math.nan, 0.0], [0.0, 0.0, 1.0]]),
    ],
)
def test_a_malformed_pose_is_refused(bad: wire.Pose) -> None:
    core = PerceptionCore(ARENA)
    with pytest.raises(wire.WireError):
        check_pose(bad)
    with pytest.raises(wire.WireError):
        core.on_pose(bad)
    assert core.poses == []


@pytest.mark.parametrize(
    ("range_", "bearing"),
    [(-1.0, 0.0), (0.0, 0.0), (math.inf, 0.0), (2.0, math.nan), (1e300, 0.0)],
)
def test_a_malformed_beacon_sighting_is_refused(range_: float, bearing: float) -> None:
    batch = wire.BeaconBatch(
        t=1.0, sightings=[wire.BeaconSighting(beacon="b1", range=range_, bearing=bearing)]
    )
    with pytest.raises(wire.WireError, match=r"sightings\[0\]"):
        PerceptionCore(ARENA).on_beacons(batch)
    check_beacons(wire.BeaconBatch(t=1.0, sightings=[]), 8.0)


@pytest.mark.parametrize(
    ("sensor", "range_", "t"),
    [(24, 1.0, 1.0), (-1, 1.0, 1.0), (3, -0.5, 1.0), (3, 1.0, math.inf), (3, 11.0, 1.0)],
)
def test_a_malformed_sonar_range_is_refused(sensor: int, range_: float, t: float) -> None:
    batch = wire.SonarBatch(t=1.0, ranges=[wire.SonarRange(t=t, sensor=sensor, range=range_)])
    with pytest.raises(wire.WireError, match=r"ranges\[0\]"):
        PerceptionCore(ARENA).on_sonar(batch)
    quiet = wire.SonarBatch(t=1.0, ranges=[wire.SonarRange(t=1.0, sensor=3, range=None)])
    check_sonar(quiet, 24, 10.0)


def test_no_correction_without_an_estimate_or_while_it_is_exact() -> None:
    core = PerceptionCore(ARENA)
    seen = [wire.BeaconSighting(beacon="b3", range=6.0, bearing=math.pi / 2)]
    assert core.on_beacons(wire.BeaconBatch(t=1.0, sightings=seen)) == []
    core.on_pose(pose(1.0, cov=[[0.0] * 3] * 3))
    assert core.on_beacons(wire.BeaconBatch(t=1.0, sightings=seen)) == []


def test_corrections_hold_the_estimate_on_a_60_m_loop() -> None:
    """Two laps of a 7.5 m square among three beacons: odometry alone drifts, the
    corrections keep the estimate within centimetres of the truth all the way."""
    legs = ["m 7.5, 0.5, 0.5", "t 90, 45, 45"] * 8
    corrected = Loop(ARENA, (6.25, 6.25, 0.0), seed=0)
    drifting = Loop(ARENA, (6.25, 6.25, 0.0), seed=0, corrections=False)
    for loop in (corrected, drifting):
        for leg in legs:
            loop.do(leg)
    assert corrected.sent > 500  # about one a report tick (every third) with a beacon in sight
    assert max(corrected.errors) < 0.3
    assert corrected.errors[-1] < 0.05
    assert drifting.sent == 0
    assert drifting.errors[-1] > 0.3
    assert drifting.errors[-1] > 10 * corrected.errors[-1]
    assert corrected.events == [] and drifting.events == []  # an empty arena


def _walk(path: list[tuple[float, float]], at: float) -> WorldScript:
    intruder = Intruder(name="i1", path=path, speed=0.8)
    return WorldScript(events=(IntruderEvent(at=at, intruder=intruder),))


def _truth(loop: Loop, t: float) -> tuple[float, float]:
    """Where the sim had the intruder at the tick ending at t."""
    (move,) = [e for e in loop.world if e.kind == "intruder" and abs(e.t - t) < 1e-9]
    return move.detail["x"], move.detail["y"]


def test_an_intruder_walking_in_view_is_reported_within_2_s() -> None:
    loop = Loop(ARENA, CENTRE, world=_walk([(12.5, 13.0), (12.5, 7.0)], at=1.7))
    loop.wait(9.0)
    intruders = [e for e in loop.events if e.kind == "intruder"]
    assert intruders, loop.events
    first = intruders[0]
    assert first.t <= 1.7 + 2.0
    assert math.dist((first.x, first.y), _truth(loop, first.t)) < 1.0
    assert {e.detail["track"] for e in loop.events} == {first.detail["track"]}


@pytest.mark.parametrize(
    "path", [[(13.0, 6.0), (13.0, 14.0)], [(14.0, 8.0), (11.5, 13.0)], [(12.5, 13.0), (12.5, 7.0)]]
)
@pytest.mark.parametrize("at", [1.0, 1.3])
def test_intruders_walking_past_are_reported_before_they_leave(
    path: list[tuple[float, float]], at: float
) -> None:
    """Heard about once a second, whatever the ring's phase when they come."""
    loop = Loop(ARENA, CENTRE, world=_walk(path, at))
    loop.wait(at + math.dist(*path) / 0.8 + 0.5)
    (leave,) = [e for e in loop.world if e.kind == "intruder" and e.detail["state"] == "leave"]
    intruders = [e for e in loop.events if e.kind == "intruder"]
    assert intruders and intruders[0].t <= leave.t
    assert loop.kinds() == {"intruder"}


def test_a_box_is_an_obstacle_and_never_an_intruder() -> None:
    """A box 2 m ahead, watched, then swept past as the robot turns round and drives off."""
    box = BoxEvent(at=0.5, box=Box(x=12.5, y=10.2, width=0.5, height=0.5))
    loop = Loop(ARENA, CENTRE, world=WorldScript(events=(box,)))
    loop.wait(5.0)
    loop.do("t 360, 30, 30")
    loop.do("t 90, 45, 45")
    loop.do("m 2, 0.5, 0.5")
    assert loop.kinds() == {"obstacle"}
    assert loop.events[0].t < 5.0
    for event in loop.events:  # on the west face (y 9.95 to 10.45), the one in view, or
        assert event.x == pytest.approx(12.25, abs=0.1)  # up to 0.1 m beyond its ends:
        assert 9.85 < event.y < 10.55  # a track confirmed from two echoes is placed that loosely


@pytest.mark.parametrize("closed", [True, False])
def test_a_door_closed_while_the_map_says_open_is_an_obstacle(closed: bool) -> None:
    """In the demo building's corridor facing the vision lab's door, 1.5 m away."""
    network = load_network(DEMO_BUILDING)
    door = DoorEvent(at=0.0, door="d-vision", open=not closed)
    loop = Loop(network, (18.75, 7.5, -math.pi / 2), world=WorldScript(events=(door,)))
    loop.wait(6.0)
    if not closed:
        assert loop.events == []
        return
    assert loop.kinds() == {"obstacle"}
    assert (loop.events[-1].x, loop.events[-1].y) == pytest.approx((18.75, 6.0), abs=0.1)


def test_the_same_seed_gives_the_same_events() -> None:
    runs = []
    for _ in range(2):
        loop = Loop(ARENA, CENTRE, seed=4, world=_walk([(13.0, 6.0), (13.0, 14.0)], at=1.0))
        loop.wait(6.0)
        runs.append(loop.events)
    assert runs[0] and runs[0] == runs[1]


def test_echoes_of_the_walls_alone_are_expected() -> None:
    """A robot turning and driving in the empty arena hears only its walls."""
    loop = Loop(ARENA, (15.0, 5.0, 0.0))
    loop.do("t 360, 45, 45")
    loop.do("m 1.5, 0.5, 0.5")
    loop.do("t 135, 45, 45")
    loop.do("m 3, 0.5, 0.5")
    assert loop.events == []
    assert np.mean(loop.errors) < 0.05
