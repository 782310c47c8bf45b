"""Segments from sonar: tangent-line fits of readings placed from their own instant, their
covariance against Monte Carlo, their coherence, and the line geometry's Jacobians."""

from __future__ import annotations

import math

import numpy as np
import pytest

from ronde.perception import localization, segments
from ronde.perception.lines import Line, reanchor_jacobian, rigid_covariance, rigid_jacobian
from ronde.perception.localization import SPAN, SPAN_SLACK
from ronde.perception.readings import again

from perception_scenes import ROBOT, drive, firings, readings, wall, window_of

SIGMA_R = ROBOT.sonar_sigma
HALF = ROBOT.sonar_half_angle


def fitted(tilt: float):
    window = window_of(drive())
    heard = firings(window, wall(tilt), until=3.0)
    return window, heard, segments.fit(readings(window, heard, np.zeros(len(heard))), HALF, SIGMA_R)


@pytest.mark.parametrize("tilt", [7.5, 0.0, -3.0])
def test_a_wall_heard_along_a_drive_is_fitted_as_the_tangent_line(tilt: float) -> None:
    """Readings of one or two sensors over two ring turns: the line they are tangent to is
    the wall's, exactly when the ranges are exact (the beam axis points would be up to
    r tan(12.5 deg) off it)."""
    _, _, found = fitted(tilt)
    assert found is not None and len(found.readings) >= 2
    assert math.degrees(found.line.alpha) == pytest.approx(90.0 + tilt, abs=1e-6)
    surface = wall(tilt)
    for end in found.segment.ends:  # the extent's ends lie on the wall
        a, b = np.array(surface.a), np.array(surface.b)
        cross = (b - a)[0] * (end - a)[1] - (b - a)[1] * (end - a)[0]
        assert abs(cross) / np.linalg.norm(b - a) < 1e-6
    assert segments.coherent(found, SIGMA_R)


@pytest.mark.parametrize("tilt", [7.5, 0.0, -3.0])
def test_the_fit_covariance_agrees_with_monte_carlo(tilt: float) -> None:
    """Ranges perturbed by sigma_r and the window's poses by their joint covariance, 2000
    fits: each standard deviation of (rho, alpha) within 7 % of the analytic one, and the
    correlation within 0.07 (the sampling error of a standard deviation from 2000 draws is
    1.6 %, of a correlation about 0.022; the rest is the fit's nonlinearity, about 3 %). -3 deg puts
    the true normal 0.5 deg from the edge of a beam, where a fit clamped to the beams would
    be biased."""
    window, heard, nominal = fitted(tilt)
    C = segments.covariance(nominal, window)
    truth = window.X.copy()
    values, vectors = np.linalg.eigh(window.Sigma)
    root = vectors * np.sqrt(np.clip(values, 0.0, None))
    rng = np.random.default_rng(1)
    samples = []
    for _ in range(2000):
        window.X = truth + (root @ rng.standard_normal(len(values))).reshape(-1, 3)
        noisy = readings(window, heard, SIGMA_R * rng.standard_normal(len(heard)))
        found = segments.fit(noisy, HALF, SIGMA_R)
        line = found.line.about(nominal.line.c).facing(nominal.line.alpha)
        samples.append([line.rho, math.remainder(line.alpha - nominal.line.alpha, 2 * math.pi)])
    sampled = np.cov(np.array(samples).T)
    assert np.sqrt(np.diag(sampled)) == pytest.approx(np.sqrt(np.diag(C)), rel=0.07)
    correlation = C[0, 1] / math.sqrt(C[0, 0] * C[1, 1])
    sampled_correlation = sampled[0, 1] / math.sqrt(sampled[0, 0] * sampled[1, 1])
    assert sampled_correlation == pytest.approx(correlation, abs=0.07)


def test_the_fit_jacobians_in_the_poses_agree_with_finite_differences() -> None:
    window, _, found = fitted(7.5)
    truth = window.X.copy()
    for index, G in found.G.items():
        for k in range(3):
            X = truth.copy()
            X[window.indices.index(index), k] += 1e-6
            window.X = X
            moved = segments.fit([again(r, window, ROBOT) for r in found.readings], HALF, SIGMA_R)
            line = moved.line.about(found.line.c).facing(found.line.alpha)
            numeric = (np.array([line.rho, line.alpha]) - found.line.z) / 1e-6
            assert numeric == pytest.approx(G[:, k], abs=1e-5)
        window.X = truth


def test_readings_of_two_surfaces_are_not_coherent() -> None:
    """Readings of a wall and of a second wall 0.3 m nearer, by the same sensor: the
    residuals are not range noise."""
    window = window_of(drive())
    near = firings(window, wall(0.0, y=1.7), until=1.5)
    far = firings(window, wall(0.0), until=4.4)[-3:]
    found = segments.fit(
        readings(window, near + far, np.zeros(len(near) + len(far))), HALF, SIGMA_R
    )
    assert found is not None and not segments.coherent(found, SIGMA_R)


def test_readings_from_one_place_find_the_direction_from_the_beams_alone() -> None:
    """One sensor firing twice from the same place: tangent to any line through the circle's
    point within the beam, so a square-on fit, its normal the beam's axis with the variance
    of a uniform spread over the beam, and the depths that must agree."""
    window = window_of(drive(dS=0.0, dth=0.0))
    heard = firings(window, wall(0.0), until=3.0)
    assert len({h[1] for h in heard}) == 1
    found = segments.fit(readings(window, heard, np.zeros(len(heard))), HALF, SIGMA_R)
    assert found.square_on and math.degrees(found.line.alpha) == pytest.approx(90.0)
    assert found.C_ranges[1, 1] == pytest.approx((2 * HALF) ** 2 / 12)
    assert found.C_ranges[0, 0] == pytest.approx(SIGMA_R**2 / len(heard))
    assert segments.coherent(found, SIGMA_R)
    deeper = readings(window, heard, np.array([0.0, 0.1]))
    assert not segments.coherent(segments.fit(deeper, HALF, SIGMA_R), SIGMA_R)


def test_readings_driving_straight_at_a_wall_find_the_direction_from_the_beams_alone() -> None:
    """The front sensor driving north at a wall across its path, the depth changing 3 cm
    less than the 0.72 m travel (two sigmas of the ranges' noise): a normal tilted 16 deg
    to either side fits both readings exactly, so the fit is square-on, its normal the beam's
    axis."""
    window = window_of(drive(dS=0.04, dth=0.0, X0=(0.0, 0.0, math.pi / 2)))
    heard = [h for h in firings(window, wall(0.0, y=4.0), until=3.0) if h[1] == 0][:2]
    found = segments.fit(readings(window, heard, np.array([0.0, 0.03])), HALF, SIGMA_R)
    assert found.square_on and math.degrees(found.line.alpha) == pytest.approx(90.0)
    assert found.C_ranges[1, 1] == pytest.approx((2 * HALF) ** 2 / 12)


def test_reanchoring_and_rigid_motion_jacobians_agree_with_finite_differences() -> None:
    line = Line(c=np.array([1.0, 2.0]), rho=0.3, alpha=0.7, C=np.zeros((2, 2)))
    c2 = np.array([-0.5, 3.0])
    J = reanchor_jacobian(line.alpha, line.c - c2)
    for k, (dr, da) in enumerate([(1e-6, 0.0), (0.0, 1e-6)]):
        moved = Line(c=line.c, rho=line.rho + dr, alpha=line.alpha + da, C=line.C).about(c2)
        numeric = (moved.z - line.about(c2).z) / 1e-6
        assert numeric == pytest.approx(J[:, k], abs=1e-6)
    pivot = np.array([0.5, -1.0])
    R = rigid_jacobian(line, pivot)
    for k in range(3):
        d = np.zeros(3)
        d[k] = 1e-6
        rot = np.array([[math.cos(d[2]), -math.sin(d[2])], [math.sin(d[2]), math.cos(d[2])]])
        foot = pivot + rot @ (line.foot - pivot) + d[:2]
        alpha = line.alpha + d[2]
        n = np.array([math.cos(alpha), math.sin(alpha)])
        numeric = (np.array([float(n @ (foot - line.c)), alpha]) - line.z) / 1e-6
        assert numeric == pytest.approx(R[:, k], abs=1e-5)


def test_the_written_out_rigid_covariance_is_j_q_j_transposed() -> None:
    """rigid_covariance in plain floats equals J Q J^T in numpy to rounding, for symmetric
    and (rounding's) slightly asymmetric Q."""
    rng = np.random.default_rng(0)
    for _ in range(100):
        line = Line(c=rng.normal(size=2), rho=rng.normal(), alpha=rng.uniform(-3, 3), C=np.eye(2))
        pivot = rng.normal(size=2)
        A = rng.normal(size=(3, 3))
        for Q in (A @ A.T, A @ A.T + 1e-9 * A):
            J = rigid_jacobian(line, pivot)
            found = np.array(rigid_covariance(line, pivot.tolist(), Q.tolist()))
            assert found == pytest.approx(J @ Q @ J.T, rel=1e-12, abs=1e-12)


def test_the_energy_from_sums_of_products_is_the_sum_of_squared_residuals() -> None:
    """The fit's E(alpha) = sum (n . u_k + dr_k)^2 and its derivatives, and the spread of
    the u_k along the tangent, computed from the sums of products of u and dr, equal the
    direct sums and np.std (and E' its finite difference)."""
    rng = np.random.default_rng(1)
    for _ in range(100):
        m = int(rng.integers(2, 10))
        u = rng.normal(size=(m, 2))
        u -= u.mean(axis=0)
        dr = rng.normal(size=m) * 0.1
        x, y = u[:, 0], u[:, 1]
        moments = tuple(float(v) for v in (x @ x, x @ y, y @ y, x @ dr, y @ dr, dr @ dr))
        alpha = float(rng.uniform(-math.pi, math.pi))
        n = np.array([math.cos(alpha), math.sin(alpha)])
        t = np.array([-math.sin(alpha), math.cos(alpha)])
        g = u @ n + dr
        direct = (g @ g, 2 * g @ (u @ t), 2 * ((u @ t) @ (u @ t) - g @ (u @ n)))
        assert segments._energy(alpha, moments) == pytest.approx(direct, rel=1e-9, abs=1e-12)
        spread = segments._spread(alpha, moments, m)
        assert spread == pytest.approx(float(np.std(u @ t)), rel=1e-9, abs=1e-12)
        h = 1e-6
        E = [segments._energy(alpha + k * h, moments)[0] for k in (-1, 0, 1)]
        assert segments._energy(alpha, moments)[1] == pytest.approx(
            (E[2] - E[0]) / (2 * h), rel=1e-5, abs=1e-6
        )


@pytest.mark.parametrize("tilt", [7.5, 0.0, -3.0, 40.0])
def test_a_fit_is_no_longer_than_its_sensor_positions_spread(tilt: float) -> None:
    """The bound localization skips a waiting fit by (localization._may_span): the extent
    of any fit of readings of one wall, exact or noisy, heard driving slowly and less
    slowly, runs of 2 to 6 of them, lies within the diagonal of their sensor positions'
    bounding box, to within SPAN_SLACK; both sides of SPAN are met."""
    rng = np.random.default_rng(0)
    sides = {True: 0, False: 0}
    for dS in (0.005, 0.02):
        window = window_of(drive(n=200, dS=dS, dth=0.004))
        heard = firings(window, wall(tilt), until=15.0)
        for noise in (0.0, SIGMA_R, 10 * SIGMA_R):
            found = readings(window, heard, noise * rng.standard_normal(len(heard)))
            for size in range(2, 7):
                for start in range(len(found) - size + 1):
                    group = found[start : start + size]
                    fit = segments.fit(group, HALF, SIGMA_R)
                    if fit is None or fit.square_on:
                        continue
                    xs, ys = zip(*(r.s.tolist() for r in group), strict=True)
                    diagonal = math.hypot(max(xs) - min(xs), max(ys) - min(ys))
                    assert 2 * fit.segment.half_length <= diagonal + SPAN_SLACK
                    may = localization._may_span(group)
                    assert may == (diagonal + SPAN_SLACK >= SPAN)
                    sides[may] += 1
    assert min(sides.values()) >= 50
