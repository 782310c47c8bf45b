"""The sim core: driving, encoders, collisions, doors, boxes, sensors in ticks, determinism,
the robot's own wheels drawn per seed, and the statistics of their slip."""

import itertools
import math

import numpy as np
import pytest

from ronde.places.model import Beacon, Door, Place, PlaceNetwork
from ronde.robot import RobotConfig
from ronde.sim.core import SimConfig, SimCore, TickOutput, start_pose
from ronde.sim.drive import EXACT, Wheels, filter_form
from ronde.sim.script import Intruder, IntruderEvent, WorldScript

PERFECT = SimConfig(tolerances=EXACT, slip=0.0)  # nominal wheels that never slip: kinematics
EXACT_ROBOT = RobotConfig(sonar_sigma=0.0, sonar_dropout=0.0)
OPEN_FLOOR = PlaceNetwork(name="floor", places={})
ACCEL = RobotConfig().max_wheel_accel
TICK = SimConfig().tick


def building(door_open: bool = True) -> PlaceNetwork:
    """Two rooms side by side, 5 x 6 m each, a 1.4 m door d1 in the wall between them."""
    return PlaceNetwork(
        name="two-rooms",
        places={"west": Place(x=2.0, y=3.0), "east": Place(x=7.5, y=3.0, heading=180)},
        walls=[
            [(0, 0), (10, 0), (10, 6), (0, 6), (0, 0)],
            [(5, 0), (5, 2.3)],
            [(5, 3.7), (5, 6)],
        ],
        doors={"d1": Door(segment=((5, 2.3), (5, 3.7)), open=door_open)},
        beacons={"b-east": Beacon(x=8.0, y=3.0), "b-west": Beacon(x=2.0, y=5.0)},
    )


def drive(core: SimCore, left: float, right: float, ticks: int) -> list:
    """Order the wheels before every tick, as the vehicle controller does."""
    outputs = []
    for _ in range(ticks):
        core.set_motors(left, right)
        outputs.append(core.tick())
    return outputs


def ramped_travel(speed: float, seconds: float) -> float:
    """Rim travel from rest at `speed` for `seconds` with the acceleration ramp."""
    ramp = speed / ACCEL
    return speed * seconds - speed * ramp / 2


def corners(truth) -> list[tuple[float, float]]:
    c, s = math.cos(truth.theta), math.sin(truth.theta)
    return [
        (truth.x + c * bx - s * by, truth.y + s * bx + c * by)
        for bx in (-0.3, 0.9)
        for by in (-0.4, 0.4)
    ]


def test_equal_orders_drive_along_the_heading():
    core = SimCore(OPEN_FLOOR, RobotConfig(), (1.0, 2.0, 0.3), config=PERFECT)
    out = drive(core, 0.4, 0.4, 20)[-1]
    d = ramped_travel(0.4, 20 * TICK)
    assert out.truth.x == pytest.approx(1.0 + d * math.cos(0.3), abs=1e-9)
    assert out.truth.y == pytest.approx(2.0 + d * math.sin(0.3), abs=1e-9)
    assert out.truth.theta == pytest.approx(0.3, abs=1e-12)
    assert out.truth.v_s == pytest.approx(0.4)
    assert out.clock.t == pytest.approx(1.6) and out.clock.tick == 20


def test_opposite_orders_turn_in_place():
    core = SimCore(OPEN_FLOOR, RobotConfig(), (1.0, 2.0, 0.0), config=PERFECT)
    out = drive(core, -0.3, 0.3, 10)[-1]
    w = RobotConfig().wheel_base
    assert out.truth.theta == pytest.approx(2 * ramped_travel(0.3, 10 * TICK) / w, abs=1e-9)
    assert (out.truth.x, out.truth.y) == pytest.approx((1.0, 2.0), abs=1e-12)
    assert out.truth.v_theta == pytest.approx(2 * 0.3 / w)


def test_acceleration_is_limited():
    core = SimCore(OPEN_FLOOR, RobotConfig(), (0.0, 0.0, 0.0), config=PERFECT)
    outputs = drive(core, 1.5, 1.5, 12)
    assert outputs[0].truth.x == pytest.approx(ACCEL * TICK**2 / 2)
    speeds = [0.0] + [out.truth.v_s for out in outputs]
    assert all(b - a <= ACCEL * TICK + 1e-9 for a, b in itertools.pairwise(speeds))
    assert speeds[-1] == pytest.approx(1.5)


def test_watchdog_stops_the_robot_half_a_second_after_the_last_order():
    core = SimCore(OPEN_FLOOR, RobotConfig(), (0.0, 0.0, 0.0), config=PERFECT)
    core.set_motors(0.4, 0.4)
    outputs = [core.tick() for _ in range(12)]
    assert outputs[5].truth.v_s == pytest.approx(0.4)  # t = 0.48 s
    assert 0 < outputs[6].truth.v_s < 0.4  # t = 0.56 s: braking since 0.5 s
    assert outputs[11].truth.v_s == 0.0
    # 0.2 s ramp up, 0.3 s cruise, 0.2 s ramp down
    assert outputs[11].truth.x == pytest.approx(0.04 + 0.12 + 0.04, abs=1e-9)


def test_encoders_count_rim_travel_in_whole_counts():
    robot = RobotConfig()
    k = robot.metres_per_count
    core = SimCore(OPEN_FLOOR, robot, (0.0, 0.0, 0.0), config=PERFECT)
    out = drive(core, 0.4, 0.4, 20)[-1]
    travel = ramped_travel(0.4, 20 * TICK)
    assert isinstance(out.encoders.left, int) and isinstance(out.encoders.right, int)
    assert out.encoders.left == out.encoders.right == math.floor(travel / k + 1e-9)
    assert out.truth.x == pytest.approx(travel)

    core = SimCore(OPEN_FLOOR, robot, (0.0, 0.0, 0.0), config=PERFECT)
    out = drive(core, -0.3, 0.3, 7)[-1]
    travel = ramped_travel(0.3, 7 * TICK)
    assert out.encoders.right == math.floor(travel / k + 1e-9)
    assert out.encoders.left == math.floor(-travel / k + 1e-9)


def test_encoders_ignore_slip():
    core = SimCore(OPEN_FLOOR, RobotConfig(), (0.0, 0.0, 0.0), seed=4)
    quiet = SimCore(OPEN_FLOOR, RobotConfig(), (0.0, 0.0, 0.0), config=PERFECT)
    noisy_out, quiet_out = drive(core, 0.5, 0.6, 20)[-1], drive(quiet, 0.5, 0.6, 20)[-1]
    assert noisy_out.encoders == quiet_out.encoders
    assert noisy_out.truth.x != quiet_out.truth.x


def test_a_smaller_left_wheel_curves_the_robot_left():
    e = 0.02
    wheels = Wheels.nominal(RobotConfig(), imbalance=e)
    core = SimCore(OPEN_FLOOR, RobotConfig(), (0.0, 0.0, 0.0), config=PERFECT, wheels=wheels)
    out = drive(core, 0.5, 0.5, 25)[-1]
    travel = ramped_travel(0.5, 25 * TICK)
    assert out.truth.theta == pytest.approx(travel * e / RobotConfig().wheel_base, rel=1e-9)
    assert out.truth.y > 0
    assert out.encoders.left == out.encoders.right  # the encoders cannot tell


def test_driving_into_a_wall_stops_with_one_collision_and_never_passes_through():
    core = SimCore(building(), RobotConfig(), (2.0, 1.0, 0.0), seed=2)
    outputs = drive(core, 1.0, 1.0, 60)
    events = [e for out in outputs for e in out.events]
    assert [(e.kind, e.detail["with"]) for e in events] == [("collision", "wall")]
    assert events[0].detail["x"] == pytest.approx(4.98, abs=0.02)
    assert all(x < 4.98 for out in outputs for x, _ in corners(out.truth))
    hit = next(i for i, out in enumerate(outputs) if out.events)
    stalled = outputs[hit + 1 :]
    assert all(out.truth.v_s == 0.0 for out in stalled)
    assert len({(out.encoders.left, out.encoders.right, out.truth.x) for out in stalled}) == 1
    backing = drive(core, -0.5, -0.5, 10)[-1]
    assert backing.truth.x < outputs[-1].truth.x - 0.2


def test_no_motion_ever_takes_the_body_through_a_wall():
    network = building(door_open=False)
    rng = np.random.default_rng(7)
    collided = 0
    for seed in range(12):
        heading = rng.uniform(-math.pi, math.pi)
        speed = rng.uniform(0.5, 1.5) * rng.choice([-1.0, 1.0])
        bend = rng.uniform(-0.1, 0.1)
        core = SimCore(network, RobotConfig(), (2.5, 3.0, heading), seed=seed)
        outputs = drive(core, speed * (1 - bend), speed * (1 + bend), 80)
        collided += any(e.kind == "collision" for out in outputs for e in out.events)
        for out in outputs:  # wall surfaces are 2 cm off the wall lines; allow 2 mm overlap
            for x, y in corners(out.truth):
                assert 0.018 < x < 4.982 and 0.018 < y < 5.982, (seed, out.truth)
    assert collided == 12  # every run ends pressed against a wall or the door


def test_a_closed_door_is_a_wall_and_an_open_one_is_not():
    core = SimCore(building(door_open=True), EXACT_ROBOT, (2.0, 3.0, 0.0), config=PERFECT)
    core.set_door("d1", False)
    first = core.tick()
    assert [(e.kind, e.detail) for e in first.events] == [("door", {"door": "d1", "open": False})]
    assert first.sonar.ranges[0].sensor == 0
    assert first.sonar.ranges[0].range == pytest.approx(5.0 - 2.9)  # the door, from the nose
    events = [e for out in drive(core, 0.5, 0.5, 60) for e in out.events]
    assert [(e.kind, e.detail["with"]) for e in events] == [("collision", "door:d1")]
    assert core.truth().x + 0.9 < 4.98 + 1e-6

    core = SimCore(building(door_open=False), EXACT_ROBOT, (2.0, 3.0, 0.0), config=PERFECT)
    core.set_door("d1", True)
    first = core.tick()
    assert [(e.kind, e.detail) for e in first.events] == [("door", {"door": "d1", "open": True})]
    assert first.sonar.ranges[0].range is None  # the far wall is beyond the sonar's 5 m
    outputs = drive(core, 0.5, 0.5, 100)
    assert not any(out.events for out in outputs)
    assert core.truth().x - 0.3 > 5.0  # the whole robot is through


def test_a_box_that_appears_is_an_obstacle_and_echoes():
    core = SimCore(OPEN_FLOOR, EXACT_ROBOT, (0.0, 0.0, 0.0), config=PERFECT)
    core.add_box(3.0, 0.0, 0.5, 2.0)
    first = core.tick()
    assert first.events[0].kind == "box"
    assert first.sonar.ranges[0].range == pytest.approx(2.75 - 0.9)
    events = [e for out in drive(core, 0.5, 0.5, 80) for e in out.events]
    assert [(e.kind, e.detail["with"]) for e in events] == [("collision", "box")]
    assert core.truth().x + 0.9 < 2.75


def test_sonars_fire_in_turn_every_sixty_milliseconds():
    core = SimCore(building(), RobotConfig(), (2.0, 3.0, 0.0))
    ranges = [r for _ in range(30) for r in core.tick().sonar.ranges]
    assert [r.sensor for r in ranges] == [i % 24 for i in range(40)]
    assert [r.t for r in ranges] == pytest.approx([0.06 * (i + 1) for i in range(40)])


def _report(core: SimCore) -> TickOutput:
    """The next tick the robot reports its beacon and sonar readings on."""
    while True:
        out = core.tick()
        if out.clock.tick % core.robot.report_every == 0:
            return out
        assert out.beacons is None


def test_beacons_are_sighted_on_report_ticks_through_open_doors_only():
    robot = RobotConfig(beacon_sigma_range=0.0, beacon_sigma_bearing=0.0)
    core = SimCore(building(), robot, (2.0, 3.0, 0.5), config=PERFECT)
    out = _report(core)
    assert out.beacons is not None and out.beacons.t == out.clock.t
    seen = {s.beacon: (s.range, s.bearing) for s in out.beacons.sightings}
    assert seen == {
        "b-east": pytest.approx((6.0, -0.5)),
        "b-west": pytest.approx((2.0, math.pi / 2 - 0.5)),
    }
    core.set_door("d1", False)
    assert [s.beacon for s in _report(core).beacons.sightings] == ["b-west"]
    off = SimCore(building(), robot, (2.0, 3.0, 0.0), config=SimConfig(beacons_on=False))
    assert all(off.tick().beacons is None for _ in range(3))


def test_the_same_seed_gives_the_same_world_bit_for_bit():
    def run(seed: int, sonars_on: bool = True, trial: int = 0) -> tuple[list, list]:
        core = SimCore(
            building(),
            RobotConfig(),
            (2.0, 3.0, 0.0),
            seed=seed,
            config=SimConfig(sonars_on=sonars_on),
            trial=trial,
        )
        truths, sonar = [], []
        for k in range(500):
            core.set_motors(0.3 + 0.2 * math.sin(k / 20), 0.3 + 0.2 * math.cos(k / 15))
            out = core.tick()
            truths.append(out.truth)
            sonar.append(out.sonar)
        return truths, sonar

    truths, sonar = run(11)
    again_truths, again_sonar = run(11)
    assert truths == again_truths and sonar == again_sonar
    assert run(12)[0] != truths
    assert run(11, sonars_on=False)[0] == truths  # the sonars draw from their own stream
    assert run(11, trial=1)[0] != truths  # another drive of the same robot slips otherwise


def test_every_seed_is_a_robot_of_its_own_within_the_tolerances():
    robot, tolerances = RobotConfig(), SimConfig().tolerances
    robots = [SimCore(OPEN_FLOOR, robot, (0.0, 0.0, 0.0), seed=seed).wheels for seed in range(50)]
    assert len(set(robots)) == 50
    imbalances = [wheels.imbalance for wheels in robots]
    low, high = tolerances.imbalance
    assert all(low - 1e-12 <= abs(e) <= high + 1e-12 for e in imbalances)
    assert min(imbalances) < 0 < max(imbalances)  # either wheel is the larger
    for wheels in robots:
        mean = (wheels.left_radius + wheels.right_radius) / 2
        assert abs(mean / robot.wheel_radius - 1) <= tolerances.radius + 1e-12
        assert abs(wheels.wheel_base / robot.wheel_base - 1) <= tolerances.wheel_base + 1e-12
    trials = [SimCore(OPEN_FLOOR, robot, (0.0, 0.0, 0.0), seed=7, trial=t).wheels for t in range(3)]
    assert trials == [robots[7]] * 3  # trials of a seed are drives of one robot
    assert SimCore(OPEN_FLOOR, robot, (0.0, 0.0, 0.0), config=PERFECT).wheels == Wheels.nominal(
        robot
    )


def slip_errors(orders: tuple[float, float], ticks: int, stop_ticks: int, seeds: int):
    """(x, y, theta) of many seeded runs of the same orders on nominal wheels, and the
    run's without slip."""

    def run(seed: int, config: SimConfig):
        core = SimCore(OPEN_FLOOR, RobotConfig(), (0.0, 0.0, 0.0), seed=seed, config=config)
        drive(core, *orders, ticks)
        drive(core, 0.0, 0.0, stop_ticks)
        t = core.truth()
        return t.x, t.y, t.theta

    quiet = SimConfig(tolerances=EXACT, slip=0.0, sonars_on=False, beacons_on=False)
    noisy = SimConfig(tolerances=EXACT, sonars_on=False, beacons_on=False)
    ideal = np.array(run(0, quiet))
    return np.array([run(seed, noisy) for seed in range(seeds)]) - ideal, ideal


def test_each_wheel_slips_with_a_variance_growing_with_its_travel():
    # 2 s at 0.5 m/s, ramps symmetric, then braking: exactly 1 m, both wheels 1 m each
    errors, ideal = slip_errors((0.5, 0.5), 25, 4, 200)
    assert ideal[0] == pytest.approx(1.0)
    rate, w = SimConfig().slip, RobotConfig().wheel_base
    # the sample variance of n = 200 draws is within about +-30 % of the truth (chi-square, 3 sigma)
    along = (rate * 1.0 + rate * 1.0) / 4  # dS = (sl + sr) / 2
    heading = (rate * 1.0 + rate * 1.0) / w**2  # dtheta = (sr - sl) / w
    assert np.var(errors[:, 0], ddof=1) / along == pytest.approx(1.0, abs=0.3)
    assert np.var(errors[:, 2], ddof=1) / heading == pytest.approx(1.0, abs=0.3)
    assert abs(np.mean(errors[:, 2])) < 3 * math.sqrt(heading / 200)


def test_turning_on_the_spot_slips_the_heading_and_the_wheel_axis_centre():
    w = RobotConfig().wheel_base
    errors, ideal = slip_errors((-0.3, 0.3), 10, 3, 200)
    angle = ideal[2]
    assert angle == pytest.approx(2 * 0.3 * 10 * TICK / w)
    rolled = angle * w / 2  # each wheel's travel
    rate = SimConfig().slip
    assert np.var(errors[:, 2], ddof=1) / (2 * rate * rolled / w**2) == pytest.approx(1, abs=0.3)
    wander = np.var(errors[:, 0], ddof=1) + np.var(errors[:, 1], ddof=1)
    assert wander / (2 * rate * rolled / 4) == pytest.approx(1, abs=0.3)
    # the same in the filter's form (docs/design.md §3.1, ronde.robot), as calibration finds it
    form = filter_form(rate, w)
    assert form.k_rot * angle == pytest.approx(2 * rate * rolled / w**2)
    assert form.k_pivot * angle == pytest.approx(2 * rate * rolled / 4)


def test_start_pose_reads_a_place_in_radians():
    assert start_pose(building(), "east") == pytest.approx((7.5, 3.0, math.pi))
    assert start_pose(building(), "west") == (2.0, 3.0, 0.0)
    with pytest.raises(
        ValueError, match=r"unknown place 'wast' in two-rooms \(did you mean 'west'\?\)"
    ):
        start_pose(building(), "wast")


def test_unknown_doors_and_odd_periods_are_refused():
    core = SimCore(building(), RobotConfig(), (2.0, 3.0, 0.0))
    with pytest.raises(ValueError, match="unknown door 'd9'"):
        core.set_door("d9", False)
    with pytest.raises(ValueError, match=r"tick of 0\.081 s is not a whole number"):
        SimCore(building(), RobotConfig(), (2.0, 3.0, 0.0), config=SimConfig(tick=0.081))


def test_ticks_with_nothing_in_reach_move_the_body_as_pymunk_would() -> None:
    """Where no obstacle or intruder is within reach for a tick the steps skip pymunk; the
    world is the same, bit for bit, as when pymunk runs every step (here the robot
    wanders both rooms, brushes walls, and an intruder crosses its way)."""
    walk = IntruderEvent(at=3.0, intruder=Intruder(name="i1", path=[(9, 1), (1, 5)], speed=0.6))

    def run(skipping: bool) -> tuple[list, int]:
        core = SimCore(building(), RobotConfig(), (2.0, 3.0, 0.0), seed=7)
        core.schedule(WorldScript(events=(walk,)))
        if not skipping:
            core._free = lambda: False  # type: ignore[method-assign]
        outputs, free = [], 0
        for k in range(600):
            free += core._free()
            core.set_motors(0.4 + 0.3 * math.sin(k / 25), 0.4 + 0.3 * math.cos(k / 17))
            out = core.tick()
            outputs.append((out.truth, out.encoders, out.sonar, out.beacons, out.events))
        return outputs, free

    skipped, free = run(True)
    stepped, none = run(False)
    assert skipped == stepped
    assert none == 0 and 100 < free < 550  # both kinds of tick were run
    assert any(e.kind == "collision" for *_, events in skipped for e in events)
