"""Odometric pose and covariance (§4.4-4.5), ResetPos and CorrectPos (§4.2)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from ronde.angles import wrap
from ronde.robot import OdometryNoise
from ronde.vehicle.odometry import Odometry, positive_definite, predict_covariance

NOISE = OdometryNoise(k_s=1e-3, k_pivot=4e-4, k_drift=2e-3, k_rot=3e-3)


def reference_covariance(
    C: np.ndarray, theta: float, dS: float, dth: float, noise: OdometryNoise
) -> np.ndarray:
    """docs/design.md §3.1 written with matrices: Fx C Fx^T + Fu diag(var_S, var_th) Fu^T + Cw,
    var_S with the turn's term k_pivot |dth| (ronde.robot)."""
    Fx = np.array([[1, 0, -dS * math.sin(theta)], [0, 1, dS * math.cos(theta)], [0, 0, 1]])
    Fu = np.array([[math.cos(theta), 0], [math.sin(theta), 0], [0, 1]])
    Q = np.diag([noise.k_s * abs(dS) + noise.k_pivot * abs(dth), noise.k_rot * abs(dth)])
    Cw = np.diag([0, 0, noise.k_drift * abs(dS)])
    return Fx @ C @ Fx.T + Fu @ Q @ Fu.T + Cw


def random_covariance(rng: np.random.Generator) -> np.ndarray:
    A = rng.normal(size=(3, 3))
    return A @ A.T + 0.1 * np.eye(3)


def moved(odometry: Odometry, steps: int = 5) -> Odometry:
    for _ in range(steps):
        odometry.predict(0.05, 0.02)
    return odometry


def test_pose_integrates_at_the_mid_heading() -> None:
    odometry = Odometry(NOISE)
    odometry.predict(0.1, 0.2)
    assert odometry.pose == pytest.approx((0.1 * math.cos(0.1), 0.1 * math.sin(0.1), 0.2))
    odometry.predict(1.0, 0.0)
    x, y, theta = odometry.pose
    assert x == pytest.approx(0.1 * math.cos(0.1) + math.cos(0.2))
    assert y == pytest.approx(0.1 * math.sin(0.1) + math.sin(0.2))
    assert theta == pytest.approx(0.2)


def test_pose_drives_backwards_and_wraps_heading() -> None:
    odometry = Odometry(NOISE, pose=(1.0, 2.0, math.pi - 0.1))
    odometry.predict(-0.5, 0.3)
    x, y, theta = odometry.pose
    mid = math.pi + 0.05
    assert x == pytest.approx(1.0 - 0.5 * math.cos(mid))
    assert y == pytest.approx(2.0 - 0.5 * math.sin(mid))
    assert theta == pytest.approx(-math.pi + 0.2)


def test_covariance_by_hand_on_a_straight_line() -> None:
    C = predict_covariance(np.zeros((3, 3)), 0.0, 1.0, 0.0, NOISE)
    assert np.allclose(C, np.diag([NOISE.k_s, 0.0, NOISE.k_drift]), atol=1e-15)
    # second metre along x: heading variance spreads into y (Fx[1][2] = dS)
    C = predict_covariance(C, 0.0, 1.0, 0.0, NOISE)
    k_s, k_d = NOISE.k_s, NOISE.k_drift
    expected = [[2 * k_s, 0, 0], [0, k_d, k_d], [0, k_d, 2 * k_d]]
    assert np.allclose(C, expected, atol=1e-15)


def test_covariance_by_hand_for_a_turn_on_the_spot() -> None:
    # the heading by k_rot; the point between the wheels wanders along the heading by k_pivot
    C = predict_covariance(np.zeros((3, 3)), 1.0, 0.0, -0.5, NOISE)
    c, s = math.cos(1.0), math.sin(1.0)
    wander = NOISE.k_pivot * 0.5
    expected = [[wander * c * c, wander * c * s, 0], [wander * c * s, wander * s * s, 0], [0, 0, 0]]
    expected[2][2] = NOISE.k_rot * 0.5
    assert np.allclose(C, expected, atol=1e-15)


@pytest.mark.parametrize("seed", range(20))
def test_covariance_equals_the_matrix_form(seed: int) -> None:
    rng = np.random.default_rng(seed)
    C = random_covariance(rng)
    theta, dS, dth = rng.uniform(-math.pi, math.pi), rng.normal(0, 0.1), rng.normal(0, 0.1)
    expected = reference_covariance(C, theta, dS, dth, NOISE)
    assert np.max(np.abs(np.array(predict_covariance(C, theta, dS, dth, NOISE)) - expected)) < 1e-12
    nested = C.tolist()
    assert predict_covariance(nested, theta, dS, dth, NOISE) == predict_covariance(
        C, theta, dS, dth, NOISE
    )


def test_covariance_grows_with_distance_travelled() -> None:
    odometry = Odometry(NOISE)
    previous = odometry.covariance
    for _ in range(50):
        odometry.predict(0.02, 0.001)
        C = odometry.covariance
        assert np.trace(C) > np.trace(previous)
        assert C[2, 2] > previous[2, 2]
        assert np.linalg.det(C) >= np.linalg.det(previous)  # det Fx = 1: only the noise adds
        previous = C
    assert np.all(np.linalg.eigvalsh(previous) > 0)


def test_covariance_stays_put_at_rest() -> None:
    odometry = moved(Odometry(NOISE))
    C = odometry.covariance
    odometry.predict(0.0, 0.0)
    assert np.array_equal(odometry.covariance, C)


def test_reset_sets_pose_and_covariance() -> None:
    odometry = moved(Odometry(NOISE))
    C = odometry.covariance
    odometry.reset((1.0, -2.0, 4.0))
    assert odometry.pose == (1.0, -2.0, pytest.approx(4.0 - 2 * math.pi))
    assert np.array_equal(odometry.covariance, C)
    odometry.reset([0.0, 0.0, 0.0], np.diag([0.1, 0.2, 0.3]))
    assert odometry.pose == (0.0, 0.0, 0.0)
    assert np.array_equal(odometry.covariance, np.diag([0.1, 0.2, 0.3]))


@pytest.mark.parametrize(
    ("pose", "covariance", "message"),
    [
        ((0.0, 0.0), None, "pose must be 3 finite numbers"),
        ((0.0, math.nan, 0.0), None, "pose must be 3 finite numbers"),
        ((0.0, 0.0, 0.0), np.eye(2), "covariance must be a 3x3 matrix"),
        ((0.0, 0.0, 0.0), np.diag([1.0, 1.0, math.inf]), "covariance must have finite"),
        ((0.0, 0.0, 0.0), np.diag([1.0, 1.0, -1.0]), "covariance must be positive definite"),
        ((0.0, 0.0, 0.0), [[1, 0.1, 0], [0, 1, 0], [0, 0, 1]], "covariance must be symmetric"),
    ],
)
def test_bad_reset_changes_nothing(pose: tuple, covariance: object, message: str) -> None:
    odometry = moved(Odometry(NOISE))
    before = odometry.pose, odometry.covariance
    with pytest.raises(ValueError, match=message):
        odometry.reset(pose, covariance)
    assert odometry.pose == before[0]
    assert np.array_equal(odometry.covariance, before[1])


def test_correct_applies_the_gain() -> None:
    odometry = moved(Odometry(NOISE))
    (x, y, theta), C = odometry.pose, odometry.covariance
    K = 0.5 * np.eye(3)
    Y = (0.1, -0.2, 0.04)
    odometry.correct(Y, K)
    assert odometry.pose == pytest.approx((x + 0.05, y - 0.1, theta + 0.02))
    assert np.allclose(odometry.covariance, C - K @ C)
    assert np.array_equal(odometry.covariance, odometry.covariance.T)


def test_correct_with_a_kalman_gain() -> None:
    odometry = moved(Odometry(NOISE), steps=20)
    C = odometry.covariance
    H = np.array([[1.0, 0.0, 0.0]])  # an observation of x
    S = H @ C @ H.T + 1e-4
    K = C @ H.T / S
    nu = 0.01
    x, y, theta = odometry.pose
    Y = np.array([nu, 0.0, 0.0])
    odometry.correct(Y, K @ H)
    assert odometry.pose == pytest.approx(tuple(np.array([x, y, theta]) + (K * nu).ravel()))
    assert np.allclose(odometry.covariance, (np.eye(3) - K @ H) @ C)
    assert odometry.covariance[0, 0] < C[0, 0]


def test_correct_wraps_heading() -> None:
    odometry = moved(Odometry(NOISE, pose=(0.0, 0.0, 3.0)))
    theta = odometry.theta
    odometry.correct((0.0, 0.0, 1.0), 0.5 * np.eye(3))
    assert odometry.theta == pytest.approx(wrap(theta + 0.5))
    assert -math.pi <= odometry.theta < math.pi


def test_correct_refuses_a_pose_that_overflows() -> None:
    odometry = moved(Odometry(NOISE, pose=(1e308, 0.0, 0.0)))
    before = odometry.pose, odometry.covariance
    with pytest.raises(ValueError, match=r"corrected pose X \+ K Y is not finite"):
        odometry.correct((1.7e308, 0.0, 0.0), 0.9 * np.eye(3))
    assert odometry.pose == before[0]
    assert np.array_equal(odometry.covariance, before[1])


@pytest.mark.parametrize(
    ("Y", "K", "message"),
    [
        ((0.0, 0.0), np.eye(3) / 2, "innovation Y must be 3 finite numbers"),
        ((0.0, math.inf, 0.0), np.eye(3) / 2, "innovation Y must be 3 finite numbers"),
        ((0.0, 0.0, 0.0), np.eye(2), "gain K must be a 3x3 matrix"),
        ((0.0, 0.0, 0.0), np.diag([0.5, math.nan, 0.5]), "gain K must be a 3x3 matrix"),
        ((0.1, 0.0, 0.0), np.eye(3), "corrected covariance C - K C must be positive definite"),
        ((0.1, 0.0, 0.0), 1.5 * np.eye(3), "must be positive definite"),
        ((0.1, 0.0, 0.0), [[0.5, 0.4, 0], [0, 0.5, 0], [0, 0, 0.5]], "must be symmetric"),
        ((0.1, 0.0, 0.0), np.diag([0.5, 0.25, 0.5]), "C - K C must be symmetric"),
    ],
)
def test_bad_correction_changes_nothing(Y: tuple, K: object, message: str) -> None:
    odometry = moved(Odometry(NOISE), steps=20)
    before = odometry.pose, odometry.covariance
    with pytest.raises(ValueError, match=message):
        odometry.correct(Y, K)
    assert odometry.pose == before[0]
    assert np.array_equal(odometry.covariance, before[1])


def test_the_float_check_of_a_covariance_decides_as_numpy_does() -> None:
    """positive_definite takes the symmetric positive definite matrices numpy's Cholesky
    factorises, and refuses the others, with numpy's symmetrisation (C + C^T) / 2."""
    rng = np.random.default_rng(0)
    taken = refused = 0
    for _ in range(2000):
        A = rng.normal(size=(3, 3))
        C = A @ A.T if rng.random() < 0.5 else (A + A.T) / 2  # positive definite, or maybe not
        C = C + rng.normal(scale=1e-12, size=(3, 3))  # a little asymmetry, well within tolerance
        try:
            np.linalg.cholesky((C + C.T) / 2)
            numpy_takes = True
        except np.linalg.LinAlgError:
            numpy_takes = False
        try:
            ours = np.array(positive_definite(C.tolist(), "C"))
        except ValueError:
            assert not numpy_takes
            refused += 1
            continue
        assert numpy_takes
        assert np.array_equal(ours, (C + C.T) / 2)
        taken += 1
    assert taken > 900 and refused > 300
