"""Odometric pose and covariance (§4.4-4.5, docs/design.md §3.1), with ResetPos and
CorrectPos (§4.2).

The pose X = (x, y, theta) is integrated from (dS, dtheta) each cycle; its covariance
grows by the odometric error model of `ronde.robot.OdometryNoise`, whose rates calibration
finds (ronde.calibrate); the simulated robot slips in its own way (sim.drive). The
covariance is kept as nested tuples of floats: the prediction is plain float arithmetic,
several times faster than 3x3 numpy products.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from math import cos, sin

import numpy as np

from ronde.angles import wrap
from ronde.robot import OdometryNoise

Matrix3 = tuple[tuple[float, float, float], tuple[float, float, float], tuple[float, float, float]]
State = tuple[float, float, float, Matrix3]  # x, y, theta, C

SYMMETRY_TOLERANCE = 1e-9  # relative to the largest entry


def predict_covariance(
    C: np.ndarray | Sequence[Sequence[float]],
    theta: float,
    dS: float,
    dth: float,
    noise: OdometryNoise,
) -> Matrix3:
    """C := Fx C Fx^T + Fu diag(var_S, var_th) Fu^T + Cw (§4.5), theta the heading before.

    Fx = [[1, 0, -dS sin th], [0, 1, dS cos th], [0, 0, 1]], Fu = [[cos th, 0], [sin th, 0],
    [0, 1]], var_S = k_s |dS| + k_pivot |dth|, var_th = k_rot |dth|,
    Cw = diag(0, 0, k_drift |dS|).
    C is symmetric; only its upper triangle is read. Returns nested tuples of floats
    (`np.array(...)` of them is the 3x3 matrix).
    """
    if isinstance(C, np.ndarray):
        C = C.tolist()
    (a, b, c), (_, d, e), (_, _, f) = C
    cs = cos(theta)
    sn = sin(theta)
    p = -dS * sn  # Fx[0][2]
    q = dS * cs  # Fx[1][2]
    var_s = noise.k_s * abs(dS) + noise.k_pivot * abs(dth)
    xt = c + p * f
    yt = e + q * f
    xx = a + p * c + p * xt + var_s * cs * cs
    xy = b + p * e + q * xt + var_s * cs * sn
    yy = d + q * e + q * yt + var_s * sn * sn
    tt = f + noise.k_rot * abs(dth) + noise.k_drift * abs(dS)
    return (xx, xy, xt), (xy, yy, yt), (xt, yt, tt)


def positive_definite(C: Sequence[Sequence[float]], what: str) -> Matrix3:
    """A 3x3 C symmetrized, as floats; ValueError unless its entries are finite and it is
    symmetric (within SYMMETRY_TOLERANCE of its largest entry) and positive definite (its
    Cholesky factor L, C = L L^T, exists). Plain float arithmetic: several times faster
    than numpy on a 3x3 matrix."""
    (a, b, c), (d, e, f), (g, h, i) = C
    if not _finite(a, b, c, d, e, f, g, h, i):
        raise ValueError(f"{what} must have finite entries")
    scale = max(abs(a), abs(b), abs(c), abs(d), abs(e), abs(f), abs(g), abs(h), abs(i), 1e-300)
    if max(abs(b - d), abs(c - g), abs(f - h)) > SYMMETRY_TOLERANCE * scale:
        raise ValueError(f"{what} must be symmetric")
    b, c, f = (b + d) / 2, (c + g) / 2, (f + h) / 2
    # C = L L^T: l10 = b / l00, l20 = c / l00, l21 = (f - l20 l10) / l11, and each of
    # l00^2 = a, l11^2 = e - l10^2, l22^2 = i - l20^2 - l21^2 must be positive
    if a > 0:
        l10, l20 = b / math.sqrt(a), c / math.sqrt(a)
        l11_squared = e - l10 * l10
        if l11_squared > 0:
            l21 = (f - l20 * l10) / math.sqrt(l11_squared)
            if i - l20 * l20 - l21 * l21 > 0:
                return (a, b, c), (b, e, f), (c, f, i)
    raise ValueError(f"{what} must be positive definite")


def check_covariance(C: np.ndarray, what: str) -> np.ndarray:
    """C symmetrized; ValueError unless a finite, symmetric, positive definite 3x3 matrix."""
    if C.shape != (3, 3):
        raise ValueError(f"{what} must be a 3x3 matrix, got shape {C.shape}")
    return np.array(positive_definite(C.tolist(), what))


def _as_matrix3(C: np.ndarray) -> Matrix3:
    (a, b, c), (d, e, f), (g, h, i) = C.tolist()
    return (a, b, c), (d, e, f), (g, h, i)


class Odometry:
    """The estimated pose and its covariance."""

    def __init__(self, noise: OdometryNoise, pose: tuple[float, float, float] = (0.0, 0.0, 0.0)):
        """Start at a pose known exactly: C = 0."""
        self.noise = noise
        self.x, self.y, self.theta = float(pose[0]), float(pose[1]), wrap(float(pose[2]))
        self._cov: Matrix3 = ((0.0, 0.0, 0.0), (0.0, 0.0, 0.0), (0.0, 0.0, 0.0))

    @property
    def pose(self) -> tuple[float, float, float]:
        return self.x, self.y, self.theta

    @property
    def covariance(self) -> np.ndarray:
        """A copy of C as a 3x3 array."""
        return np.array(self._cov)

    @property
    def cov_rows(self) -> list[list[float]]:
        """C as rows of floats, as a message carries it (without making an array)."""
        return [list(row) for row in self._cov]

    @property
    def state(self) -> State:
        """(x, y, theta, C), immutable: what `restore` takes back."""
        return self.x, self.y, self.theta, self._cov

    def restore(self, state: State) -> None:
        """Go back to a state `state` gave."""
        self.x, self.y, self.theta, self._cov = state

    def predict(self, dS: float, dth: float) -> None:
        """Integrate one cycle's displacement (§4.4) and grow the covariance (§4.5)."""
        theta = self.theta
        mid = theta + dth / 2
        self.x += dS * cos(mid)
        self.y += dS * sin(mid)
        self.theta = wrap(theta + dth)
        self._cov = predict_covariance(self._cov, theta, dS, dth, self.noise)

    def reset(
        self,
        pose: Sequence[float],
        covariance: np.ndarray | Sequence[Sequence[float]] | None = None,
    ) -> None:
        """ResetPos (§4.2): set X, and C when given; ValueError and no change if invalid."""
        X = np.asarray(pose, dtype=float)
        if X.shape != (3,) or not np.all(np.isfinite(X)):
            raise ValueError(f"pose must be 3 finite numbers [x, y, theta], got {list(pose)!r}")
        if covariance is not None:
            C = check_covariance(np.asarray(covariance, dtype=float), "covariance")
            self._cov = _as_matrix3(C)
        self.x, self.y, self.theta = float(X[0]), float(X[1]), wrap(float(X[2]))

    def correct(self, Y: Sequence[float], K: np.ndarray | Sequence[Sequence[float]]) -> None:
        """CorrectPos (§4.2): X := X + K Y; C := C - K C, symmetrized.

        ValueError and no change if Y is not 3 finite numbers, K not a finite 3x3 matrix, or
        the corrected covariance not symmetric positive definite.
        """
        y = _finite_row(Y)
        gain = _finite_matrix(K)
        if y is None:
            raise ValueError("innovation Y must be 3 finite numbers")
        if gain is None:
            raise ValueError("gain K must be a 3x3 matrix of finite numbers")
        (a0, a1, a2), (b0, b1, b2), (c0, c1, c2) = C = self._cov
        difference = [  # row i of C - K C: C's row i less K's row i times C
            (
                x0 - (k0 * a0 + k1 * b0 + k2 * c0),
                x1 - (k0 * a1 + k1 * b1 + k2 * c1),
                x2 - (k0 * a2 + k1 * b2 + k2 * c2),
            )
            for (k0, k1, k2), (x0, x1, x2) in zip(gain, C, strict=True)
        ]
        corrected = positive_definite(difference, "corrected covariance C - K C")
        dx, dy, dth = (k[0] * y[0] + k[1] * y[1] + k[2] * y[2] for k in gain)
        if not _finite(self.x + dx, self.y + dy, self.theta + dth):
            raise ValueError("corrected pose X + K Y is not finite")
        self.x += dx
        self.y += dy
        self.theta = wrap(self.theta + dth)
        self._cov = corrected


def _finite(*values: float) -> bool:
    """Whether every value is finite."""
    return all(map(math.isfinite, values))


def _finite_row(values: Sequence[float] | np.ndarray) -> tuple[float, float, float] | None:
    """Three finite floats, or None."""
    try:
        a, b, c = values
        a, b, c = float(a), float(b), float(c)
    except (TypeError, ValueError):
        return None
    return (a, b, c) if _finite(a, b, c) else None


def _finite_matrix(rows: Sequence[Sequence[float]] | np.ndarray) -> Matrix3 | None:
    """A 3x3 matrix of finite floats, or None."""
    if len(rows) != 3:
        return None
    r0, r1, r2 = (_finite_row(row) for row in rows)
    return (r0, r1, r2) if r0 and r1 and r2 else None
