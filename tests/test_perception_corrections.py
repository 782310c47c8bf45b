"""Corrections of the pose: the window's joint covariance, every observation's Jacobian
against finite differences, the gates as chi-square bounds of the observation's dimension,
and the pose-space `CorrectPos Y, K` the vehicle applies."""

from __future__ import annotations

import math
from statistics import NormalDist

import numpy as np
import pytest

from ronde import wire
from ronde.perception import beacons, corrections, segments, small
from ronde.perception.corrections import GATES, pose_space
from ronde.perception.lines import Line
from ronde.perception.readings import again
from ronde.perception.window import PoseWindow, step, step_jacobian
from ronde.places.model import Beacon
from ronde.vehicle import protocol
from ronde.vehicle.core import VehicleCore
from ronde.wire import BeaconSighting

from perception_scenes import ROBOT, drive, firings, readings, wall, window_of


def test_the_gates_are_the_chi_square_bounds_of_the_dimension() -> None:
    """99.9 %: for one degree of freedom the square of the normal quantile, for two
    -2 ln(0.001)."""
    assert GATES[1] == pytest.approx(NormalDist().inv_cdf(1 - 0.001 / 2) ** 2, abs=0.01)
    assert GATES[2] == pytest.approx(-2 * math.log(0.001), abs=0.01)


def test_a_new_estimate_is_correlated_with_the_past_through_its_step() -> None:
    """Cov(X_new, X_i) = F Cov(X_last, X_i), F the vehicle's own (docs/design.md §3.7)."""
    poses = drive(n=5)
    window = window_of(poses)
    X = np.array([poses[-2].x, poses[-2].y, poses[-2].theta])
    F = step_jacobian(X, poses[-1].v_s * 0.08)
    last, before = window.indices[-1], window.indices[-2]
    cross = window.Sigma[window._block(last), window._block(before)]
    assert cross == pytest.approx(F @ np.array(poses[-2].cov))
    assert window.now[1] == pytest.approx(np.array(poses[-1].cov))


def test_the_step_jacobian_agrees_with_finite_differences_to_first_order() -> None:
    """The vehicle's F leaves out dS dtheta/2 in the heading (O(dS dtheta))."""
    X, dS, dth = np.array([1.0, 2.0, 0.6]), 0.04, 0.001
    F = step_jacobian(X, dS)
    for k in range(3):
        d = np.zeros(3)
        d[k] = 1e-7
        numeric = (step(X + d, dS, dth) - step(X, dS, dth)) / 1e-7
        assert numeric == pytest.approx(F[:, k], abs=dS * dth)


def test_an_estimate_that_does_not_follow_restarts_the_window() -> None:
    poses = drive(n=5)
    window = window_of(poses)
    jumped = wire.Pose(
        **{**{f: getattr(poses[-1], f) for f in poses[-1].__struct_fields__}, "t": 0.4, "x": 9.0}
    )
    window.add(jumped)
    assert len(window) == 1 and window.restarts == 2


def test_retaining_estimates_keeps_their_joint_covariance() -> None:
    window = window_of(drive(n=10))
    keep = [window.indices[2], window.indices[5]]
    before = window.covariance([*keep, window.last])
    window.retain(set(keep))
    assert len(window) == 3
    assert window.covariance([*keep, window.last]) == pytest.approx(before)


def test_a_delayed_observation_gains_f_c_then_h_through_the_window() -> None:
    """A range to a known wall taken at a past estimate, no correction since: its gain on
    the current estimate is F C_then H^T S^-1 (the odometric step's error being
    independent of the past), F the composition of the steps."""
    poses = drive(n=12)
    window = window_of(poses)
    then = window.indices[3]
    H = np.array([[0.2, -0.9, 0.3]])
    R = np.array([[1e-4]])
    F = np.eye(3)
    for pose in poses[4:]:
        prev = poses[poses.index(pose) - 1]
        F = step_jacobian(np.array([prev.x, prev.y, prev.theta]), pose.v_s * 0.08) @ F
    C_then = np.array(poses[3].cov)
    S = H @ C_then @ H.T + R
    assert window.cross_covariance({then: H}) == pytest.approx(F @ C_then @ H.T)
    assert window.innovation_covariance({then: H}, R) == pytest.approx(S)


def test_the_wall_range_jacobian_agrees_with_finite_differences() -> None:
    window = window_of(drive())
    heard = firings(window, wall(7.5), until=1.0)
    reading = readings(window, heard, np.zeros(len(heard)))[0]
    surface = Line(c=np.array([0.0, 2.0]), rho=0.0, alpha=math.radians(97.5), C=np.zeros((2, 2)))
    obs = corrections.wall_range(reading, surface, ROBOT.sonar_sigma, "w")
    truth = window.X.copy()
    for k in range(3):
        X = truth.copy()
        X[window.indices.index(reading.index), k] += 1e-6
        window.X = X
        moved = corrections.wall_range(
            again(reading, window, ROBOT), surface, ROBOT.sonar_sigma, "w"
        )
        numeric = -(moved.nu - obs.nu) / 1e-6  # nu = r - r*(X): d nu / dX = -H
        assert numeric == pytest.approx(obs.G[reading.index][:, k], abs=1e-6)
    window.X = truth
    assert abs(obs.nu[0]) < 1e-9  # exact range, exact pose


def test_the_wall_segment_observation_is_the_fit_against_the_surface() -> None:
    """nu = (rho_w - rho, alpha_w - alpha) about the segment's centroid, G the fit's
    Jacobian in the poses (tested against finite differences in test_perception_segments)."""
    window = window_of(drive())
    heard = firings(window, wall(7.5), until=3.0)
    found = segments.fit(
        readings(window, heard, np.zeros(len(heard))), ROBOT.sonar_half_angle, ROBOT.sonar_sigma
    )
    shifted = Line(c=np.array([0.0, 2.05]), rho=0.0, alpha=math.radians(97.5), C=np.zeros((2, 2)))
    obs = corrections.wall_segment(found, shifted, 3.0, "w")
    assert obs.nu[1] == pytest.approx(0.0, abs=1e-9)
    assert obs.nu[0] == pytest.approx(0.05 * math.cos(math.radians(7.5)), abs=1e-9)
    assert pytest.approx(found.C_ranges) == obs.R


@pytest.mark.parametrize("form", ["range-bearing", "bearing", "range"])
def test_beacon_forms_and_their_jacobians_agree_with_finite_differences(form: str) -> None:
    X = np.array([1.0, 2.0, 0.4])
    landmark = Beacon(x=4.0, y=6.0, sigma=0.02)
    p = beacons.partial(beacons.predict(X, landmark), form)
    assert p.z.shape == (len(beacons.FORMS[form]),)
    for k in range(3):
        d = np.zeros(3)
        d[k] = 1e-7
        numeric = (beacons.partial(beacons.predict(X + d, landmark), form).z - p.z) / 1e-7
        assert numeric == pytest.approx(p.H[:, k], abs=1e-5)
    for k, (dx, dy) in enumerate([(1e-7, 0.0), (0.0, 1e-7)]):
        moved = Beacon(x=landmark.x + dx, y=landmark.y + dy, sigma=0.02)
        numeric = (beacons.partial(beacons.predict(X, moved), form).z - p.z) / 1e-7
        assert numeric == pytest.approx(p.J_b[:, k], abs=1e-5)
    sighting = BeaconSighting(
        beacon="b", range=float(np.hypot(3.0, 4.0)), bearing=math.atan2(4.0, 3.0) - 0.4
    )
    obs = corrections.beacon(X, 0, 0.0, sighting, landmark, ROBOT, form)
    assert obs.dim == len(beacons.FORMS[form]) and obs.gate == GATES[obs.dim]
    assert obs.nu == pytest.approx(np.zeros(obs.dim), abs=1e-12)


def test_the_vehicle_applies_the_pose_space_correction_as_the_window_conditions() -> None:
    """A delayed range and a current bearing, sent as `CorrectPos Y, K` text: the vehicle's
    estimate and covariance become the window's."""
    poses = drive(n=20)
    window = window_of(poses)
    last = poses[-1]
    vehicle = VehicleCore(ROBOT, pose=(last.x, last.y, last.theta))
    vehicle.odometry.reset((last.x, last.y, last.theta), last.cov)
    observations = [
        corrections.Observation(
            "wall-range",
            "w",
            1.0,
            np.array([0.03]),
            {window.indices[8]: np.array([[0.1, -0.98, 0.4]])},
            np.array([[1e-4]]),
        ),
        corrections.Observation(
            "beacon-bearing",
            "b",
            1.52,
            np.array([0.01]),
            {window.last: np.array([[0.05, -0.1, -1.0]])},
            np.array([[3e-4]]),
        ),
    ]
    done = corrections.apply(window, observations)
    assert all(c.accepted for c in done)
    for c in done:
        assert vehicle.command(protocol.correct_pos(c.pose.Y.tolist(), c.pose.K.tolist())).ok
    X, C = window.now
    assert np.array(vehicle.odometry.pose) == pytest.approx(X, abs=1e-12)
    assert vehicle.odometry.covariance == pytest.approx(C, abs=1e-15)


def test_pose_space_reproduces_the_change_and_refuses_a_singular_estimate() -> None:
    C = np.diag([4e-4, 1e-4, 2e-5])
    P = C @ np.array([[0.0, 1.0, 0.3]]).T
    S = np.array([[P[1, 0] + 1e-4]])
    nu = np.array([0.02])
    c = pose_space(C, P, S, nu)
    gain = P / S[0, 0]
    assert pytest.approx(gain @ nu) == c.K @ c.Y
    assert pytest.approx(gain @ P.T) == c.K @ C
    assert pose_space(np.diag([4e-4, 1e-4, 0.0]), P, S, nu) is None


def _reference_pose_space(
    C: np.ndarray, P: np.ndarray, S: np.ndarray, nu: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """K and Y as np.linalg gives them: K = P S^-1 H_eff, Y = pinv(H_eff) nu, H_eff =
    P^T C^-1."""
    gain = np.linalg.solve(S, P.T).T
    H_eff = np.linalg.lstsq(C, P, rcond=None)[0].T
    return gain @ H_eff, np.linalg.pinv(H_eff) @ nu


@pytest.mark.parametrize("m", [1, 2])
def test_the_closed_form_pose_space_is_the_linear_algebra_one(m: int) -> None:
    """Over random estimates and observations of one and two dimensions, the closed-form
    K and Y equal np.linalg's lstsq and pinv to rounding, and so do the window's gate
    (nu^T S^-1 nu) and the inverses behind them."""
    rng = np.random.default_rng(m)
    for _ in range(200):
        A = rng.normal(size=(3, 3)) * [0.05, 0.05, 0.02]
        C = A @ A.T + 1e-6 * np.eye(3)
        H = rng.normal(size=(m, 3))
        P = C @ H.T
        B = rng.normal(size=(m, m)) * 0.01
        S = H @ C @ H.T + B @ B.T + 1e-6 * np.eye(m)
        nu = rng.normal(size=m) * 0.05
        c = pose_space(C, P, S, nu)
        assert c is not None
        K, Y = _reference_pose_space(C, P, S, nu)
        assert pytest.approx(K, rel=1e-8, abs=1e-10 * np.abs(K).max()) == c.K
        assert pytest.approx(Y, rel=1e-8, abs=1e-10 * np.abs(Y).max()) == c.Y
        assert small.inverse(S) == pytest.approx(np.linalg.inv(S), rel=1e-9)
        assert small.inverse(C) == pytest.approx(np.linalg.inv(C), rel=1e-8)
        assert small.quadratic(nu, S) == pytest.approx(nu @ np.linalg.solve(S, nu), rel=1e-9)


def test_a_gross_error_is_refused_by_the_gate() -> None:
    window = PoseWindow()
    window.add(drive(n=2)[-1])
    H = np.array([[0.0, 1.0, 0.0]])
    (bad,) = corrections.apply(
        window,
        [
            corrections.Observation(
                "wall-range", "w", 0.0, np.array([1.0]), {window.last: H}, np.array([[1e-4]])
            )
        ],
    )
    assert not bad.accepted and bad.nis > GATES[1] and bad.reason == "gate"
