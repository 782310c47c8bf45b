"""The odometric filter is consistent with the simulated robot once `ronde calibrate` has
measured it (docs/design.md §3.1), and the criterion sees filters that are not.

Robots 0..9 of the simulator (each seed its own wheel errors, sim.drive) are calibrated by
ronde.calibrate's own code (the `calibrations` fixture). Each then drives a 3 m square
(four legs and four 90 degree turns, by `m` and `t` commands) on an open floor in trials
0..19, its vehicle controller calibrated: 200 runs. At the end of each leg and its turn the
error e = truth - estimate (heading wrapped) gives NEES = e^T C^-1 e. The criterion
(ronde.consistency) is ANEES over the 200 runs at those 4 instants, each inside the
two-sided chi-square band for 3 x 200 degrees of freedom at level 0.05 / 4: a consistent
filter with independent runs passes with probability >= 95 % (Bonferroni).

The runs of one robot share its calibration; over robots 0..29 (600 runs) the spread of
the robots' mean NEES is what chi-square alone gives, so the runs are as good as
independent. The calibrated filter is slightly conservative there (ANEES 2.91-2.94: the
noise rates cover calibration's residual over the whole square, so they are a little
large before its end); of 2000 draws of 10 of those 30 robots, 99 % pass.

Three filters ride along on the same encoder counts and must fail: the calibrated one with
its noise rates 1.3 times too large or 1.3 times too small (every NEES scaled by 1 / 1.3
or 1.3; `power` gives the chance that one instant alone then leaves its band, printed),
and one calibrated but for the wheel imbalance (both wheels at the mean K). Of the same
2000 draws, 0 %, 0.1 % and 0 % pass.
"""

from __future__ import annotations

import numpy as np
import pytest

from ronde.angles import wrap
from ronde.calibrate import Measurement
from ronde.calibration import Calibration, WheelPair
from ronde.consistency import Verdict, anees_test, nees, power
from ronde.places.model import PlaceNetwork
from ronde.robot import OdometryNoise, RobotConfig
from ronde.sim.core import SimConfig, SimCore
from ronde.vehicle.core import VehicleCore
from ronde.vehicle.odometry import Odometry
from ronde.vehicle.translator import Translator

from helpers import CALIBRATED

pytestmark = pytest.mark.timeout(600)  # about 30 s alone; the calibrations take a third
ROBOT = RobotConfig()
SIM = SimConfig(sonars_on=False, beacons_on=False)
TRIALS = range(20)
PATH = [("m 3, 1.4, 1.5", "t 90, 180, 360")] * 4
OPEN_FLOOR = PlaceNetwork(name="open-floor", places={})
ALPHA = 0.05
SCALE = 1.3


def scaled(noise: OdometryNoise, factor: float) -> OdometryNoise:
    return OdometryNoise(
        k_s=noise.k_s * factor, k_drift=noise.k_drift * factor, k_rot=noise.k_rot * factor
    )


def riders(calibration: Calibration) -> dict[str, tuple[Translator, Odometry]]:
    """The faulty filters, each a translator and an odometry fed the vehicle's counts."""
    k = calibration.metres_per_count
    mean = (k.left + k.right) / 2
    balanced = Calibration(
        version=calibration.version,
        metres_per_count=WheelPair(left=mean, right=mean),
        wheel_base=calibration.wheel_base,
        noise=calibration.noise,
    )
    return {
        "noise too large": (
            Translator(ROBOT, calibration),
            Odometry(scaled(calibration.noise, SCALE)),
        ),
        "noise too small": (
            Translator(ROBOT, calibration),
            Odometry(scaled(calibration.noise, 1 / SCALE)),
        ),
        "imbalance unmodelled": (Translator(ROBOT, balanced), Odometry(calibration.noise)),
    }


def nees_of_one_run(seed: int, trial: int, calibration: Calibration) -> dict[str, list[float]]:
    """NEES of the calibrated vehicle and of each rider at the end of every leg and turn."""
    sim = SimCore(OPEN_FLOOR, ROBOT, start=(0.0, 0.0, 0.0), seed=seed, config=SIM, trial=trial)
    vehicle = VehicleCore(ROBOT, calibration=calibration)
    others = riders(calibration)
    out = sim.tick()
    vehicle.step(out.encoders)
    counts = (out.encoders.left, out.encoders.right)
    found: dict[str, list[float]] = {"calibrated": [], **{name: [] for name in others}}
    for move, turn in PATH:
        for command in (move, turn):
            assert vehicle.command(command).ok
            profile = vehicle.move if command.startswith("m") else vehicle.turn
            settled = 0
            while settled < 3:  # three cycles in HOLD: the leg or turn is done
                out = sim.tick()
                motors, pose = vehicle.step(out.encoders)
                sim.set_motors(motors.left, motors.right)
                d_left, d_right = out.encoders.left - counts[0], out.encoders.right - counts[1]
                counts = (out.encoders.left, out.encoders.right)
                for translator, odometry in others.values():
                    odometry.predict(*translator.displacement(d_left, d_right))
                settled = settled + 1 if profile.state == "HOLD" else 0
        truth = np.array([out.truth.x, out.truth.y, out.truth.theta])
        estimates = {"calibrated": (pose.x, pose.y, pose.theta, np.array(pose.cov))}
        for name, (_, odometry) in others.items():
            estimates[name] = (*odometry.pose, odometry.covariance)
        for name, (x, y, theta, cov) in estimates.items():
            e = np.array([truth[0] - x, truth[1] - y, wrap(truth[2] - theta)])
            found[name].append(nees(e, cov))
    return found


@pytest.fixture(scope="module")
def verdicts(calibrations: dict[int, Measurement]) -> dict[str, Verdict]:
    runs: dict[str, list[list[float]]] = {}
    for seed in CALIBRATED:
        calibration = calibrations[seed].calibration()
        for trial in TRIALS:
            for name, values in nees_of_one_run(seed, trial, calibration).items():
                runs.setdefault(name, []).append(values)
    found = {name: anees_test(np.array(nees), dof=3, alpha=ALPHA) for name, nees in runs.items()}
    runs_count = len(CALIBRATED) * len(TRIALS)
    for name, verdict in found.items():
        print(f"{name}: {verdict}")
    for factor in (SCALE, 1 / SCALE):
        chance = power(factor, 3, runs_count, len(PATH), ALPHA)
        print(f"NEES x {factor:.3f}: one instant out of its band with probability {chance:.3f}")
    return found


def test_the_calibrated_filter_is_consistent(verdicts: dict[str, Verdict]) -> None:
    assert verdicts["calibrated"].passed, verdicts["calibrated"]


@pytest.mark.parametrize("name", ["noise too large", "noise too small", "imbalance unmodelled"])
def test_a_wrong_filter_fails(verdicts: dict[str, Verdict], name: str) -> None:
    assert not verdicts[name].passed, verdicts[name]
