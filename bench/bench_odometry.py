"""The odometry predict step (§4.4-4.5) against filterpy's ExtendedKalmanFilter.predict.

Run: .venv/bin/python bench/bench_odometry.py
Both integrate the same 20,000 encoder cycles of a curving path; the covariances must agree
to 1e-12 (relative to the largest entry). filterpy is timed twice: its bare predict() with
F and Q already set, and the full step an EKF user writes (build Fx and Q, then predict).
"""

from __future__ import annotations

import math
import time

import numpy as np
from filterpy.kalman import ExtendedKalmanFilter

from ronde.robot import OdometryNoise
from ronde.vehicle.odometry import Odometry

CYCLES = 20_000
NOISE = OdometryNoise()


def _cycles() -> list[tuple[float, float]]:
    rng = np.random.default_rng(0)
    return [(0.032 + 0.004 * rng.random(), 0.02 * math.sin(k / 50)) for k in range(CYCLES)]


def _jacobians(theta: float, dS: float, dth: float) -> tuple[np.ndarray, np.ndarray]:
    """Fx and Fu diag(var_S, var_th) Fu^T + Cw (docs/design.md §3.1)."""
    c, s = math.cos(theta), math.sin(theta)
    Fx = np.array([[1.0, 0.0, -dS * s], [0.0, 1.0, dS * c], [0.0, 0.0, 1.0]])
    Fu = np.array([[c, 0.0], [s, 0.0], [0.0, 1.0]])
    U = np.diag([NOISE.k_s * abs(dS), NOISE.k_rot * abs(dth)])
    Cw = np.diag([0.0, 0.0, NOISE.k_drift * abs(dS)])
    return Fx, Fu @ U @ Fu.T + Cw


def run_ronde(cycles: list[tuple[float, float]]) -> tuple[float, np.ndarray]:
    odometry = Odometry(NOISE)
    start = time.perf_counter()
    for dS, dth in cycles:
        odometry.predict(dS, dth)
    return time.perf_counter() - start, odometry.covariance


def run_filterpy(cycles: list[tuple[float, float]], build: bool) -> tuple[float, np.ndarray]:
    ekf = ExtendedKalmanFilter(dim_x=3, dim_z=1)
    ekf.P = np.zeros((3, 3))
    theta = 0.0
    prepared = []
    for dS, dth in cycles:  # the same headings as the integration below
        prepared.append(_jacobians(theta, dS, dth))
        theta += dth
    theta = 0.0
    start = time.perf_counter()
    for (dS, dth), (Fx, Q) in zip(cycles, prepared, strict=True):
        if build:
            Fx, Q = _jacobians(theta, dS, dth)
        ekf.F, ekf.Q = Fx, Q
        ekf.predict()
        theta += dth
    return time.perf_counter() - start, ekf.P


def main() -> None:
    cycles = _cycles()
    ours, bare, full = math.inf, math.inf, math.inf
    for _ in range(9):  # interleaved, so that a busy moment hurts all three alike
        ours = min(ours, run_ronde(cycles)[0])
        bare = min(bare, run_filterpy(cycles, build=False)[0])
        full = min(full, run_filterpy(cycles, build=True)[0])
    mine, theirs = run_ronde(cycles)[1], run_filterpy(cycles, build=True)[1]
    difference = float(np.max(np.abs(mine - theirs)) / np.max(np.abs(theirs)))
    per = 1e6 / CYCLES
    print(f"odometry predict, {CYCLES} cycles, best of 9")
    print(f"  ronde Odometry.predict:                       {ours * per:6.2f} us/cycle")
    print(
        f"  filterpy EKF.predict, F and Q given:          {bare * per:6.2f} us/cycle"
        f"  (ronde takes {ours / bare:.2f} of it, target <= 0.20)"
    )
    print(
        f"  filterpy EKF step, Fx and Q built + predict:  {full * per:6.2f} us/cycle"
        f"  (ronde takes {ours / full:.2f} of it)"
    )
    print(f"  largest covariance difference, relative: {difference:.1e} (must be <= 1e-12)")


if __name__ == "__main__":
    main()
