"""Corrections of the estimated pose from observations of the environment (§5, docs/design.md §3.7).

Every observation is an innovation nu of dimension m with its noise C_o, linearised in the
pose estimates of the instants it was taken at (Jacobian blocks G over the pose window,
ronde.perception.window):

- "wall" (§5, 2-D): a segment fitted to sonar readings of one pre-stored wall or closed
  door, against that surface's line, both as (rho, alpha) about the segment's centroid:
  nu = (rho_w - rho, alpha_w - alpha), G = d (rho, alpha) / d X from the fit
  (ronde.perception.segments), C_o = the fit's range noise.
- "wall-range" (1-D): one sonar reading against a known surface's line
  n . (p - c) = rho, n pointing away from the sensor at p_s: r* = rho - n . (p_s - c),
  H = d r* / d X = -n^T d p_s / d X (docs/design.md §3.4, the sonar form), C_o = sigma_r^2.
- "beacon" (2-D, §5.3), "beacon-bearing" (1-D, §5.4), "beacon-range" (1-D, §5.5): a beacon
  sighting at the current instant (ronde.perception.beacons): nu = z - z*, G = H, C_o =
  J_b C_b J_b^T + the sensor's variances.

Each is gated on nu^T S^-1 nu against the chi-square bound of its own dimension,
S = G Sigma G^T + C_o, and an accepted one conditions the window. The bound is the 99.9 %
quantile (10.83 for one dimension, 13.82 for two), not the 95 % of docs/design.md §3.2:
which surface or beacon an observation is of is settled before the gate (by the model's
match and the map's explanation, or the beacon's name), so the gate only has gross errors
to reject; at 95 % a consistent filter that has drifted 2.5 sigma off, as it does one time
in twenty in a stretch without walls, rejects every observation after it and never comes
back (runs on the demo floor did).

An accepted observation's effect on the current pose, X += dX, C := C - dC with
dX = P S^-1 nu and dC = P S^-1 P^T (P = Cov(X_now, z)), is what the vehicle applies through
`CorrectPos Y, K` (X += K Y, C := C - K C): with H_eff = P^T C^-1, K = P S^-1 H_eff and
Y = pinv(H_eff) nu, so that K Y = dX (H_eff has full row rank, m <= 3) and K C = dC. For an
observation of the current pose alone, H_eff is its H, K the usual C H^T S^-1 H.
"""

from __future__ import annotations

import math
from collections.abc import Iterable
from dataclasses import dataclass, field

import numpy as np

from ronde.angles import wrap
from ronde.perception import beacons, small
from ronde.perception.beacons import PoseCorrection
from ronde.perception.lines import Line, difference
from ronde.perception.readings import Reading
from ronde.perception.segments import Fit
from ronde.perception.window import PoseWindow
from ronde.places.model import Beacon
from ronde.robot import RobotConfig
from ronde.vehicle.odometry import positive_definite
from ronde.wire import BeaconSighting

GATES = {1: 10.83, 2: 13.82}  # chi-square, 99.9 %, by dimension
KINDS = ("wall", "wall-range", "beacon", "beacon-bearing", "beacon-range")
BEACON_KINDS = {"range-bearing": "beacon", "bearing": "beacon-bearing", "range": "beacon-range"}
REPRODUCE = 1e-9  # relative: how closely K Y and K C must give dX and dC


@dataclass(frozen=True)
class Observation:
    """An innovation with its noise, linearised in the window's estimates."""

    kind: str  # one of KINDS
    source: str  # the surface or beacon observed
    t: float  # when it was observed (its last reading)
    nu: np.ndarray  # m
    G: dict[int, np.ndarray]  # window index -> m x 3
    R: np.ndarray  # m x m
    readings: tuple[Reading, ...] = ()

    @property
    def dim(self) -> int:
        return len(self.nu)

    @property
    def gate(self) -> float:
        return GATES[self.dim]


@dataclass(frozen=True)
class Correction:
    """One observation's test and, when accepted, the pose-space correction it gave."""

    observation: Observation
    S: np.ndarray
    nis: float  # nu^T S^-1 nu
    accepted: bool
    pose: PoseCorrection | None = None  # X += K Y, C := C - K C on the current estimate
    reason: str = field(default="")

    @property
    def kind(self) -> str:
        return self.observation.kind


def wall_segment(fitted: Fit, surface: Line, t: float, name: str) -> Observation:
    """A segment's (rho, alpha) against the surface's line about the segment's centroid."""
    nu = -difference(fitted.line, surface)  # nu = z_w - z, the surface facing the segment
    return Observation("wall", name, t, nu, dict(fitted.G), fitted.C_ranges, fitted.readings)


def wall_range(reading: Reading, surface: Line, sigma_r: float, name: str) -> Observation:
    """One reading's range against the surface's line (the sonar form of docs/design.md §3.4)."""
    line = surface.facing(math.atan2(math.sin(reading.axis), math.cos(reading.axis)))
    n = line.n
    predicted = line.rho - float(n @ (reading.s - line.c))  # r* = rho - n . (p_s - c)
    H = -(n @ reading.Js).reshape(1, 3)
    nu = np.array([reading.range - predicted])
    return Observation(
        "wall-range", name, reading.t, nu, {reading.index: H}, np.array([[sigma_r**2]]), (reading,)
    )


def beacon(
    X: np.ndarray,
    index: int,
    t: float,
    sighting: BeaconSighting,
    landmark: Beacon,
    robot: RobotConfig,
    form: str = "range-bearing",
) -> Observation:
    """A sighting of a beacon from the current estimate, in the sensor's form: nu = z - z*
    (the bearing wrapped), G = H, R = sigma_b^2 J_b J_b^T + C_o over the form's rows, with
    J_b J_b^T = diag(1, 1/D^2) (J_b's rows d D*/dB and d a*/dB are orthogonal, of lengths 1
    and 1/D)."""
    full = beacons.predict(X, landmark)
    D, bearing = full.z.tolist()
    p = beacons.partial(full, form)  # the rows of H the form observes
    rows = beacons.FORMS[form]
    innovation = (sighting.range - D, wrap(sighting.bearing - bearing))
    spread = (landmark.sigma**2, landmark.sigma**2 / (D * D))
    noise = (robot.beacon_sigma_range**2, robot.beacon_sigma_bearing**2)
    nu = np.array([innovation[row] for row in rows])
    R = np.array([[spread[i] + noise[i] if i == j else 0.0 for j in rows] for i in rows])
    return Observation(BEACON_KINDS[form], sighting.beacon, t, nu, {index: p.H}, R)


def pose_space(
    C: np.ndarray, P: np.ndarray, S: np.ndarray, nu: np.ndarray, S_inv: np.ndarray | None = None
) -> PoseCorrection | None:
    """`CorrectPos Y, K` for a correction dX = P S^-1 nu, dC = P S^-1 P^T of the current
    estimate (covariance C): K = P S^-1 H_eff, Y = pinv(H_eff) nu, H_eff = P^T C^-1; None
    when it does not reproduce dX and dC or the vehicle would refuse it. H_eff has full row
    rank (m <= 3), so pinv(H_eff) = H_eff^T (H_eff H_eff^T)^-1; S, C and H_eff H_eff^T are
    inverted in closed form (ronde.perception.small), S unless the caller gives S_inv."""
    try:
        gain = P @ (small.inverse(S) if S_inv is None else S_inv)  # P S^-1
        H_eff = (small.inverse(C) @ P).T  # P^T C^-1 (C symmetric)
        Y = H_eff.T @ (small.inverse(H_eff @ H_eff.T) @ nu)  # pinv(H_eff) nu
    except ZeroDivisionError:
        return None
    dX = gain @ nu
    dC = gain @ P.T
    K = gain @ H_eff
    KC = K @ C
    scale = max(*map(abs, C.ravel().tolist()), 1e-300)
    if not (_close(K @ Y, dX, REPRODUCE * math.sqrt(scale)) and _close(KC, dC, REPRODUCE * scale)):
        return None
    try:
        positive_definite((C - KC).tolist(), "C - K C")
    except ValueError:
        return None
    return PoseCorrection(Y=Y, K=K)


def _close(a: np.ndarray, b: np.ndarray, atol: float) -> bool:
    """np.allclose(a, b, rtol=REPRODUCE, atol=atol) without its overhead: |a - b| <= atol +
    REPRODUCE |b| everywhere (False where either is not finite)."""
    for x, y in zip(a.ravel().tolist(), b.ravel().tolist(), strict=True):
        if not abs(x - y) <= atol + REPRODUCE * abs(y):
            return False
    return True


def apply(window: PoseWindow, observations: Iterable[Observation]) -> list[Correction]:
    """Test the observations one after another against the window and condition it on
    each one accepted, recording the pose-space correction of each; one whose correction
    the vehicle could not take (its C near zero, or rounding) is refused and leaves the
    window alone. The observations are drawn one at a time: given a generator, each is
    made from the window as the ones before it left it (its innovation from the estimates
    they corrected, not from the figures before them)."""
    done = []
    for obs in observations:
        if not all(map(window.holds, obs.G)):
            continue
        linearised = window.linearise(obs.G, obs.R)
        S = linearised.S
        nis = small.quadratic(obs.nu, S)
        if nis > obs.gate:
            done.append(Correction(obs, S, nis, False, reason="gate"))
            continue
        _, C = window.now
        if not beacons.usable(C):
            done.append(Correction(obs, S, nis, False, reason="no uncertainty to correct"))
            continue
        try:
            S_inv = small.inverse(S)
        except ZeroDivisionError:
            done.append(Correction(obs, S, nis, False, reason="not in pose space"))
            continue
        correction = pose_space(C, linearised.P, S, obs.nu, S_inv)
        if correction is None:
            done.append(Correction(obs, S, nis, False, reason="not in pose space"))
            continue
        window.condition(linearised, obs.nu, S_inv)
        done.append(Correction(obs, S, nis, True, correction))
    return done
