"""The world script's faults in the sim core: sonars that drop out, wheels that slip, a
kidnapped robot, each reported as it starts and ends; kills and stalls only reported."""

from __future__ import annotations

import math

import pytest
from test_sim_script import two_rooms

from ronde.robot import RobotConfig
from ronde.sim.core import SimConfig, SimCore
from ronde.sim.drive import EXACT
from ronde.sim.script import parse_world

PERFECT = SimConfig(tolerances=EXACT, slip=0.0)
EXACT_ROBOT = RobotConfig(sonar_sigma=0.0, sonar_dropout=0.0)


def core(script: str = "") -> SimCore:
    sim = SimCore(two_rooms(), EXACT_ROBOT, (2.0, 3.0, 0.0), config=PERFECT)
    if script:
        sim.schedule(parse_world(script, "w", two_rooms()))
    return sim


def faults(outputs: list) -> list[tuple[int, dict]]:
    return [(out.clock.tick, e.detail) for out in outputs for e in out.events if e.kind == "fault"]


def test_a_dropout_silences_its_sonars_for_its_time_and_no_other():
    undisturbed = core()
    plain = [undisturbed.tick() for _ in range(60)]
    dropped = core("- {at: 1.0, sonar-dropout: {for: 2.0, sensors: [6, 12, 18]}}\n")
    outputs = [dropped.tick() for _ in range(60)]
    for before, after in zip(plain, outputs, strict=True):
        for heard, silent in zip(before.sonar.ranges, after.sonar.ranges, strict=True):
            deaf = 1.0 <= silent.t < 3.0 - 1e-9 and silent.sensor in (6, 12, 18)
            assert silent.range == (None if deaf else heard.range)
    heard = [r.sensor for out in plain for r in out.sonar.ranges if r.range is not None]
    assert {6, 12, 18} <= set(heard)  # there was something to hear
    assert faults(outputs) == [
        (13, {"fault": "sonar-dropout", "state": "start", "for": 2.0, "sensors": [6, 12, 18]}),
        (38, {"fault": "sonar-dropout", "state": "end"}),
    ]


def test_a_slip_moves_the_robot_by_its_factor_of_what_the_encoders_count():
    plain, slipping = core(), core("- {at: 0, slip: {for: 2.0, factor: 0.25}}\n")
    for sim in (plain, slipping):
        for _ in range(50):  # 4 s
            sim.set_motors(0.3, 0.3)
            sim.tick()
    assert slipping.encoders.counts == plain.encoders.counts
    travelled = plain.pose()[0] - 2.0
    # the first 2 s (accelerating, then at speed) count for a quarter
    first = core()
    for _ in range(25):
        first.set_motors(0.3, 0.3)
        first.tick()
    early = first.pose()[0] - 2.0
    assert slipping.pose()[0] - 2.0 == pytest.approx(travelled - 0.75 * early, abs=1e-6)


def test_a_kidnap_moves_the_truth_at_once_and_the_encoders_not_at_all():
    sim = core("- {at: 0.5, kidnap: {dx: 1.5, dy: -0.5, dtheta: 90}}\n")
    outputs = [sim.tick() for _ in range(20)]
    assert faults(outputs) == [(7, {"fault": "kidnap", "dx": 1.5, "dy": -0.5, "dtheta": 90.0})]
    truth = outputs[-1].truth
    assert (truth.x, truth.y, truth.theta) == pytest.approx((3.5, 2.5, math.pi / 2))
    assert sim.encoders.counts == (0, 0)


def test_kills_and_stalls_are_reported_at_their_times_and_change_no_world():
    script = "- {at: 1, kill: perception}\n- {at: 2, stall: {node: supervisor, for: 3}}\n"
    sim = core(script)
    outputs = [sim.tick() for _ in range(40)]
    assert faults(outputs) == [
        (13, {"fault": "kill", "node": "perception"}),
        (26, {"fault": "stall", "node": "supervisor", "for": 3.0}),
    ]
    plain = core()
    assert [plain.tick().sonar for _ in range(40)] == [out.sonar for out in outputs]


def test_the_same_seed_and_faults_give_the_same_world_bit_for_bit():
    script = """\
- {at: 0.5, sonar-dropout: {for: 3}}
- {at: 1.0, slip: {for: 2, factor: 0.6}}
- {at: 4.0, kidnap: {dx: 0.3, dtheta: -10}}
"""

    def run() -> list:
        sim = SimCore(two_rooms(), RobotConfig(), (2.0, 3.0, 0.0), seed=3)
        sim.schedule(parse_world(script, "w", two_rooms()))
        outs = []
        for k in range(100):
            sim.set_motors(0.2 + 0.1 * math.sin(k / 10), 0.2)
            out = sim.tick()
            outs.append((out.truth, out.encoders, out.sonar, out.events))
        return outs

    assert run() == run()
