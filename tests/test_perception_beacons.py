"""Beacon corrections (§5.3, docs/design.md §3.2): the equations, their pose-space form for
CorrectPos, the vehicle applying them, and their consistency over Monte Carlo trials."""

from __future__ import annotations

import math

import numpy as np
import pytest

from ronde.angles import wrap
from ronde.perception import beacons
from ronde.places.model import Beacon
from ronde.robot import RobotConfig
from ronde.vehicle import protocol
from ronde.vehicle.core import VehicleCore
from ronde.wire import BeaconSighting

ROBOT = RobotConfig(beacon_sigma_range=0.02, beacon_sigma_bearing=0.01)
BEACONS = {
    "b": Beacon(x=4.0, y=6.0, sigma=0.1),
    "north": Beacon(x=2.0, y=9.0, sigma=0.02),
    "east": Beacon(x=8.0, y=1.0, sigma=0.02),
}
X = np.array([1.0, 2.0, 0.3])
C = np.array([[0.04, 0.01, 0.002], [0.01, 0.09, -0.003], [0.002, -0.003, 0.01]])

TRIALS = 2000


def band(k: int, n: int) -> tuple[float, float]:
    """The two-sided 95 % band of the mean of n chi-square(k) draws, chi2(k n) / n, in its
    normal approximation (for k = 3, n = 2000: 3 +- 0.107; scipy's exact 2.894, 3.108)."""
    half = 1.96 * math.sqrt(2 * k / n)
    return k - half, k + half


def sighting_from(pose: np.ndarray, beacon: Beacon, name: str, noise=(0.0, 0.0)) -> BeaconSighting:
    """The sighting of `beacon` from `pose`, plus (range, bearing) noise."""
    dx, dy = beacon.x - pose[0], beacon.y - pose[1]
    return BeaconSighting(
        beacon=name,
        range=math.hypot(dx, dy) + noise[0],
        bearing=wrap(math.atan2(dy, dx) - pose[2] + noise[1]),
    )


def vehicle_at(pose: np.ndarray, cov: np.ndarray) -> VehicleCore:
    vehicle = VehicleCore(ROBOT)
    vehicle.odometry.reset(pose.tolist(), cov)
    return vehicle


def apply(vehicle: VehicleCore, texts: list[str]) -> tuple[np.ndarray, np.ndarray]:
    for text in texts:
        reply = vehicle.command(text)
        assert reply.ok, reply.error
    return np.array(vehicle.odometry.pose), vehicle.odometry.covariance


def test_range_and_bearing_update_by_hand() -> None:
    """dx = 3, dy = 4, D = 5 from (1, 2, 0.3) to (4, 6), C diagonal."""
    C0 = np.diag([0.04, 0.09, 0.01])
    a_star = math.atan2(4, 3) - 0.3
    seen = BeaconSighting(beacon="b", range=5.1, bearing=a_star + 0.02)
    u = beacons.update(X, C0, seen, BEACONS["b"], ROBOT)

    assert u.nu == pytest.approx([0.1, 0.02], abs=1e-12)
    assert pytest.approx(np.array([[-0.6, -0.8, 0.0], [0.16, -0.12, -1.0]]), abs=1e-12) == u.H
    # H C H^T + J_b (0.1^2 I) J_b^T + diag(0.02^2, 0.01^2), J_b = -H[:, :2]
    s00 = 0.36 * 0.04 + 0.64 * 0.09 + 0.01 * 1.0 + 0.0004
    s01 = -0.6 * 0.16 * 0.04 + 0.8 * 0.12 * 0.09
    s11 = 0.0256 * 0.04 + 0.0144 * 0.09 + 0.01 + 0.01 * 0.04 + 0.0001
    assert pytest.approx(np.array([[s00, s01], [s01, s11]]), abs=1e-15) == u.S
    assert (s00, s01, s11) == pytest.approx((0.0824, 0.0048, 0.01282))
    det = s00 * s11 - s01 * s01
    S_inv = np.array([[s11, -s01], [-s01, s00]]) / det
    CHt = np.array([[-0.024, 0.0064], [-0.072, -0.0108], [0.0, -0.01]])
    assert pytest.approx(CHt @ S_inv, abs=1e-12) == u.K
    nis = (s11 * 0.1**2 - 2 * s01 * 0.1 * 0.02 + s00 * 0.02**2) / det
    assert u.nis == pytest.approx(nis, rel=1e-12)
    assert u.nis == pytest.approx(0.13738, abs=1e-5)
    assert u.accepted


def test_the_bearing_innovation_is_wrapped() -> None:
    pose = np.array([0.0, 0.0, 0.0])
    beacon = Beacon(x=-5.0, y=-0.01)  # predicted bearing just above -pi
    seen = BeaconSighting(beacon="w", range=5.0, bearing=math.pi - 0.005)
    u = beacons.update(pose, C, seen, beacon, ROBOT)
    assert abs(u.nu[1]) < 0.01


def test_the_gate_rejects_an_outlier() -> None:
    good = sighting_from(X, BEACONS["b"], "b")
    outlier = sighting_from(X, BEACONS["b"], "b", noise=(2.0, 0.0))
    assert beacons.update(X, C, good, BEACONS["b"], ROBOT).accepted
    rejected = beacons.update(X, C, outlier, BEACONS["b"], ROBOT)
    assert rejected.nis > beacons.GATE_2D and not rejected.accepted
    batch = beacons.correct(X, C, [outlier], BEACONS, ROBOT)
    assert batch.accepted == []
    assert np.array_equal(batch.X_new, X) and np.array_equal(batch.C_new, C)
    assert beacons.commands(batch) == []


def test_one_sighting_in_pose_space_is_the_same_update() -> None:
    u = beacons.update(
        X, C, sighting_from(X, BEACONS["b"], "b", (0.05, -0.01)), BEACONS["b"], ROBOT
    )
    pose = beacons.pose_space(u)
    assert pytest.approx(u.K @ u.nu, abs=1e-14) == pose.K @ pose.Y
    assert pytest.approx((np.eye(3) - u.K @ u.H) @ C, abs=1e-14) == C - pose.K @ C


def test_the_vehicle_applies_one_correction_exactly() -> None:
    seen = sighting_from(X, BEACONS["b"], "b", (0.05, -0.01))
    batch = beacons.correct(X, C, [seen], BEACONS, ROBOT)
    texts = beacons.commands(batch)
    assert len(texts) == 1
    text = texts[0]
    assert text.startswith("CorrectPos [") and len(text) <= protocol.MAX_LENGTH
    pose, cov = apply(vehicle_at(X, C), texts)
    assert pose == pytest.approx(batch.X_new, abs=1e-12)
    assert cov == pytest.approx(batch.C_new, abs=1e-12)


def test_several_sightings_are_one_combined_correction() -> None:
    truth = X + np.array([0.1, -0.15, 0.02])
    sightings = [sighting_from(truth, BEACONS[name], name) for name in ("b", "north", "east")]
    batch = beacons.correct(X, C, sightings, BEACONS, ROBOT)
    assert len(batch.accepted) == 3
    texts = beacons.commands(batch)
    assert len(texts) == 1
    pose, cov = apply(vehicle_at(X, C), texts)
    assert pose == pytest.approx(batch.X_new, abs=1e-10)
    assert cov == pytest.approx(batch.C_new, rel=1e-8, abs=1e-14)
    assert np.linalg.norm(pose - truth) < 0.02  # three beacons fix the pose


def test_a_singular_combination_falls_back_to_one_command_per_sighting() -> None:
    """The same sighting twice, as predicted: both updates share one H, which constrains
    two of the three directions, so the combined K3 is singular and each sighting is sent
    as its own correction."""
    batch = beacons.correct(X, C, [sighting_from(X, BEACONS["b"], "b")] * 2, BEACONS, ROBOT)
    assert len(batch.accepted) == 2
    assert beacons.combined(batch) is None
    texts = beacons.commands(batch)
    assert len(texts) == 2
    pose, cov = apply(vehicle_at(X, C), texts)
    assert pose == pytest.approx(X, abs=1e-12)
    assert cov == pytest.approx(batch.C_new, rel=1e-9, abs=1e-15)
    assert np.trace(cov) < np.trace(C)


def test_one_beacon_seen_twice_with_innovation_is_one_nearly_singular_command() -> None:
    seen = sighting_from(X, BEACONS["b"], "b", (0.05, 0.01))
    batch = beacons.correct(X, C, [seen, seen], BEACONS, ROBOT)
    texts = beacons.commands(batch)
    assert len(texts) == 1
    pose, cov = apply(vehicle_at(X, C), texts)
    assert pose == pytest.approx(batch.X_new, abs=1e-10)
    assert cov == pytest.approx(batch.C_new, rel=1e-8, abs=1e-14)


@pytest.mark.parametrize(
    "cov",
    [
        np.zeros((3, 3)),  # the vehicle's start: the pose known exactly
        np.diag([1e-14, 1e-14, 1e-14]),
        np.diag([0.0, 0.0, 0.01]),  # turned in place only
    ],
)
def test_no_correction_when_the_covariance_is_near_zero(cov: np.ndarray) -> None:
    seen = sighting_from(X, BEACONS["b"], "b", (0.01, 0.0))
    assert beacons.commands(beacons.correct(X, cov, [seen], BEACONS, ROBOT)) == []


def test_unknown_and_too_near_beacons_are_ignored() -> None:
    near = {"here": Beacon(x=1.05, y=2.0)}
    sightings = [BeaconSighting(beacon="nowhere", range=3.0, bearing=0.1)]
    assert beacons.correct(X, C, sightings, BEACONS, ROBOT).updates == []
    sightings = [BeaconSighting(beacon="here", range=0.05, bearing=0.0)]
    assert beacons.correct(X, C, sightings, near, ROBOT).updates == []


def test_the_command_carries_the_correction_exactly() -> None:
    seen = sighting_from(X, BEACONS["b"], "b", (0.05, -0.01))
    batch = beacons.correct(X, C, [seen], BEACONS, ROBOT)
    correction = beacons.pose_space(batch.accepted[0])
    (text,) = beacons.commands(batch)
    parsed = protocol.parse(text)
    assert isinstance(parsed, protocol.CorrectPos)
    assert np.array_equal(np.array(parsed.gain), correction.K)
    assert np.array_equal(np.array(parsed.innovation), correction.Y)


def _trial(rng: np.random.Generator, prior: np.ndarray) -> tuple[float, float | None]:
    """One sighting of a beacon from a random estimate about the true pose, the beacon off
    its map position by its sigma and the sensor noisy by its own: the sighting's NIS, and
    the NEES of the corrected estimate as the vehicle holds it (None when gated out)."""
    beacon = BEACONS["b"]
    truth = X
    estimate = truth + np.linalg.cholesky(prior) @ rng.standard_normal(3)
    z = rng.standard_normal(4)
    where = Beacon(x=beacon.x + beacon.sigma * z[0], y=beacon.y + beacon.sigma * z[1])
    noise = (ROBOT.beacon_sigma_range * z[2], ROBOT.beacon_sigma_bearing * z[3])
    batch = beacons.correct(
        estimate, prior, [sighting_from(truth, where, "b", noise)], BEACONS, ROBOT
    )
    nis = batch.updates[0].nis
    texts = beacons.commands(batch)
    if not texts:
        return nis, None
    pose, cov = apply(vehicle_at(estimate, prior), texts)
    error = truth - pose
    error[2] = wrap(error[2])
    return nis, float(error @ np.linalg.solve(cov, error))


def test_nis_and_nees_are_consistent_over_monte_carlo_trials() -> None:
    rng = np.random.default_rng(7)
    prior = np.array([[0.01, 0.002, 0.0005], [0.002, 0.0225, -0.0008], [0.0005, -0.0008, 0.0012]])
    results = [_trial(rng, prior) for _ in range(TRIALS)]
    nis = np.array([n for n, _ in results])
    nees = np.array([e for _, e in results if e is not None])
    low, high = band(2, len(nis))
    assert low <= nis.mean() <= high
    assert 0.035 < np.mean(nis > beacons.GATE_2D) < 0.065  # the gate's 5 %
    assert len(nees) == np.sum(nis <= beacons.GATE_2D)
    # the error after an update is independent of its innovation: gating leaves it chi2(3)
    low, high = band(3, len(nees))
    assert low <= nees.mean() <= high
