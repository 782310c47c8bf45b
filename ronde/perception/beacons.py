"""Position corrections from beacon sightings: range and bearing to a known landmark (§5.3),
or either alone (§5.4 bearing, §5.5 range).

A sighting (D_o, a_o) of beacon B = (x_b, y_b) from the estimate X = (x_r, y_r, theta_r) with
covariance C is compared with its prediction (docs/design.md §3.2): dx = x_b - x_r, dy = y_b - y_r,
D* = hypot(dx, dy), a* = atan2(dy, dx) - theta_r, H = [[-dx/D, -dy/D, 0], [dy/D^2, -dx/D^2, -1]],
S = H C H^T + J_b C_b J_b^T + C_o, gated on nu^T S^-1 nu, K = C H^T S^-1. A sensor that
measures only the bearing (a camera, §5.4) or only the range (a radio beacon, §5.5) gives the
matching row of z*, H and J_b and its own variance: a 1-D observation, gated on its own
chi-square bound.

The vehicle takes corrections only in the pose-space form `CorrectPos Y, K` (§4.2):
X += K Y, C := C - K C, with Y a 3-vector and K 3x3, so the covariance update is the simple
form C := (I - K H) C of docs/design.md §3.2, not Joseph's form (equal for the optimal K;
the vehicle symmetrizes it and refuses it unless positive definite). One sighting becomes
K3 = K H and Y3 = pinv(H) nu (H has full row rank, so K3 Y3 = K nu and C - K3 C =
(I - K H) C). The sightings of one batch are applied in turn to a copy of (X, C) and sent as
one command with K3 = (C - C_new) C^-1 and Y3 = K3^-1 (X_new - X), or one command per
sighting when that K3 is too ill-conditioned. The protocol's `correct_pos` writes each
command with its numbers exact, and the corrections are checked as the vehicle will check
them (C - K C symmetric positive definite) before anything is sent.
"""

from __future__ import annotations

import functools
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np

from ronde.angles import wrap
from ronde.places.model import Beacon
from ronde.robot import RobotConfig
from ronde.vehicle import protocol
from ronde.vehicle.odometry import check_covariance, positive_definite
from ronde.wire import BeaconSighting

GATE_2D = 5.99  # chi-square, 2 degrees of freedom, 95 % (docs/design.md §3.2)
FORMS = {"range-bearing": [0, 1], "bearing": [1], "range": [0]}  # rows of (D*, a*) observed
MIN_VARIANCE = 1e-12  # below this smallest eigenvalue C is (near) zero: nothing to correct
MAX_CONDITION = 1e6  # of a combined K3; beyond it, one command per sighting
MIN_RANGE = 0.1  # m: nearer than this to a beacon, its bearing means nothing


@dataclass(frozen=True)
class Prediction:
    """The predicted sighting z* = (D*, a*) and its Jacobians in X and in B (§5.3)."""

    z: np.ndarray  # (D*, a*)
    H: np.ndarray  # 2x3: d z* / d X
    J_b: np.ndarray  # 2x2: d z* / d (x_b, y_b)


@dataclass(frozen=True)
class BeaconUpdate:
    """One sighting's Kalman update of (X, C), gated on its Mahalanobis distance."""

    beacon: str
    nu: np.ndarray  # innovation z - z*, bearing wrapped
    H: np.ndarray  # 2x3
    S: np.ndarray  # 2x2 innovation covariance
    K: np.ndarray  # 3x2 gain
    nis: float  # nu^T S^-1 nu
    accepted: bool  # nis within GATE_2D


@dataclass(frozen=True)
class BatchCorrection:
    """A batch of sightings applied in turn to (X, C): each update and the result."""

    X: np.ndarray  # before
    C: np.ndarray
    X_new: np.ndarray  # after (heading not wrapped: X_new - X is the correction)
    C_new: np.ndarray
    updates: list[BeaconUpdate]

    @property
    def accepted(self) -> list[BeaconUpdate]:
        return [u for u in self.updates if u.accepted]


@dataclass(frozen=True)
class PoseCorrection:
    """`CorrectPos Y, K` in the vehicle's pose space: X += K Y, C := C - K C."""

    Y: np.ndarray  # 3
    K: np.ndarray  # 3x3


def predict(X: np.ndarray, beacon: Beacon) -> Prediction:
    """z* = (D*, a*), H and J_b for a beacon seen from the estimate X (docs/design.md §3.2,
    paper §5.3)."""
    x, y, theta = X.tolist()
    dx, dy = beacon.x - x, beacon.y - y
    D2 = dx * dx + dy * dy
    D = math.sqrt(D2)
    z = np.array([D, wrap(math.atan2(dy, dx) - theta)])
    H = np.array([[-dx / D, -dy / D, 0.0], [dy / D2, -dx / D2, -1.0]])
    J_b = -H[:, :2]  # the beacon moves z* opposite to the robot
    return Prediction(z=z, H=H, J_b=J_b)


@functools.cache
def observation_noise(robot: RobotConfig) -> np.ndarray:
    """C_o of the beacon sensor: range and bearing variances (one array per robot, read
    only)."""
    noise = np.diag([robot.beacon_sigma_range**2, robot.beacon_sigma_bearing**2])
    noise.flags.writeable = False
    return noise


def partial(prediction: Prediction, form: str) -> Prediction:
    """The prediction of the rows a sensor of `form` observes (FORMS): the bearing alone
    a* = atan2(dy, dx) - theta_r, H = [dy/D^2, -dx/D^2, -1] (§5.4); the range alone
    D* = D, H = [-dx/D, -dy/D, 0] (§5.5)."""
    if form == "range-bearing":
        return prediction
    rows = FORMS[form]
    return Prediction(z=prediction.z[rows], H=prediction.H[rows], J_b=prediction.J_b[rows])


def update(
    X: np.ndarray, C: np.ndarray, sighting: BeaconSighting, beacon: Beacon, robot: RobotConfig
) -> BeaconUpdate:
    """The Kalman update of one sighting (§5.2-5.3): innovation, S, K, gate."""
    p = predict(X, beacon)
    z = np.array([sighting.range, sighting.bearing])
    nu = z - p.z
    nu[1] = wrap(nu[1])
    C_b = beacon.sigma**2 * np.eye(2)
    S = p.H @ C @ p.H.T + p.J_b @ C_b @ p.J_b.T + observation_noise(robot)  # S = HCH' + JCbJ' + Co
    nis = float(nu @ np.linalg.solve(S, nu))
    K = C @ p.H.T @ np.linalg.inv(S)  # K = C H^T S^-1
    return BeaconUpdate(sighting.beacon, nu, p.H, S, K, nis, accepted=nis <= GATE_2D)


def usable(C: np.ndarray) -> bool:
    """Whether C is positive definite and not (near) zero, something to correct: its
    smallest eigenvalue above MIN_VARIANCE, that is C - MIN_VARIANCE I positive definite."""
    (a, b, c), (d, e, f), (g, h, i) = C.tolist()
    shifted = ((a - MIN_VARIANCE, b, c), (d, e - MIN_VARIANCE, f), (g, h, i - MIN_VARIANCE))
    try:
        positive_definite(shifted, "C")
    except ValueError:
        return False
    return True


def correct(
    X: np.ndarray,
    C: np.ndarray,
    sightings: Sequence[BeaconSighting],
    beacons: Mapping[str, Beacon],
    robot: RobotConfig,
) -> BatchCorrection:
    """Apply the sightings of known beacons one after another to a copy of (X, C), each
    gated against the state the ones before it left."""
    X_new, C_new = np.array(X, dtype=float), np.array(C, dtype=float)
    updates = []
    for sighting in sightings:
        beacon = beacons.get(sighting.beacon)
        if beacon is None or math.hypot(beacon.x - X_new[0], beacon.y - X_new[1]) < MIN_RANGE:
            continue
        u = update(X_new, C_new, sighting, beacon, robot)
        updates.append(u)
        if u.accepted:
            X_new = X_new + u.K @ u.nu  # X += K nu
            C_new = C_new - u.K @ u.H @ C_new  # C := (I - K H) C
            C_new = (C_new + C_new.T) / 2
    return BatchCorrection(
        np.array(X, dtype=float), np.array(C, dtype=float), X_new, C_new, updates
    )


def pose_space(u: BeaconUpdate) -> PoseCorrection:
    """One update as K3 = K H, Y3 = pinv(H) nu: K3 Y3 = K nu and C - K3 C = (I - K H) C.
    H has full row rank, so pinv(H) = H^T (H H^T)^-1 (no SVD needed)."""
    H = u.H
    return PoseCorrection(Y=H.T @ np.linalg.solve(H @ H.T, u.nu), K=u.K @ H)


def combined(batch: BatchCorrection) -> PoseCorrection | None:
    """The whole batch as one K3 = (C - C_new) C^-1, Y3 = K3^-1 (X_new - X); None when K3
    is too ill-conditioned to carry the batch."""
    K3 = np.linalg.solve(batch.C, batch.C - batch.C_new).T  # C symmetric: (C^-1 (C - C_new))^T
    if not np.linalg.cond(K3) <= MAX_CONDITION:
        return None
    dX = batch.X_new - batch.X
    Y3 = np.linalg.solve(K3, dX)
    scale = float(np.max(np.abs(batch.C)))
    reproduced = np.allclose(K3 @ Y3, dX, rtol=1e-9, atol=1e-12) and np.allclose(
        batch.C - K3 @ batch.C, batch.C_new, rtol=1e-9, atol=1e-9 * scale
    )
    return PoseCorrection(Y=Y3, K=K3) if reproduced else None


def accepted_by_vehicle(C: np.ndarray, corrections: Sequence[PoseCorrection]) -> bool:
    """Whether the vehicle, holding covariance C, takes every correction in turn: its
    C - K C must stay symmetric positive definite (ronde.vehicle.odometry)."""
    for correction in corrections:
        try:
            C = check_covariance(C - correction.K @ C, "C - K C")
        except ValueError:
            return False
        if not np.all(np.isfinite(correction.K @ correction.Y)):
            return False
    return True


def commands(batch: BatchCorrection) -> list[str]:
    """The `CorrectPos` commands that apply the batch on the vehicle: one when it can be,
    else one per accepted sighting; none when nothing is accepted or the vehicle would
    refuse (C near zero, or a correction it cannot take)."""
    accepted = batch.accepted
    if not accepted or not usable(batch.C):
        return []
    candidates: list[list[PoseCorrection]] = []
    if len(accepted) > 1 and (whole := combined(batch)) is not None:
        candidates.append([whole])
    candidates.append([pose_space(u) for u in accepted])
    for corrections in candidates:
        if accepted_by_vehicle(batch.C, corrections):
            return [protocol.correct_pos(c.Y.tolist(), c.K.tolist()) for c in corrections]
    return []
