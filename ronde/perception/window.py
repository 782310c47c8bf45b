"""The recent pose estimates and their joint covariance: what makes an observation taken
at past instants an honest correction of the current pose (§5, docs/design.md §3.7).

The vehicle publishes its estimate X_i with covariance C_i every cycle, and the speeds
(v_s, v_theta) of the cycle that ended there, so the odometric step between two estimates
is exactly (dS, dtheta) = (v_s, v_theta) dt. The window keeps the estimates of the last
`span` seconds stacked, with the covariance of the stack: each new estimate is the last one
moved by that step (§4.4), so its cross-covariance with every estimate before it is
Cov(X_new, X_i) = F Cov(X_last, X_i) with F = [[1, 0, -dS sin theta], [0, 1, dS cos theta],
[0, 0, 1]] (the step's own error is independent of the past); its own covariance is the
vehicle's C. An observation z of the poses at some instants of the window (a sonar range
at its firing, a segment fitted from readings over a second or two) is linearised in the
stacked poses, z ~ h + G dX, and conditions the whole stack (§3.7, eqs. 5-7):
S = G Sigma G^T + C_o, Sigma := Sigma - Sigma G^T S^-1 G Sigma, X := X + Sigma G^T S^-1 nu.
Its gain on the current pose, Sigma_now G^T S^-1, is the delayed observation's
F C_then H^T S^-1 when no correction came between, and stays right when one did: the
window has conditioned the cross-covariances on it. The current pose's change is what the
vehicle must apply (ronde.perception.corrections packs it as `CorrectPos`).

An estimate that does not follow from the last by its step (a ResetPos, or a correction the
window did not make) starts the window afresh from it.
"""

from __future__ import annotations

import bisect
import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from ronde import wire
from ronde.angles import wrap

FOLLOW_TOLERANCE = 1e-6  # m and rad: an estimate further than this from the last moved by its
# step did not come from it
TIME_SLACK = 1e-9  # s


Pose3 = np.ndarray  # (x, y, theta)


def moved(X: tuple[float, float, float], dS: float, dth: float) -> tuple[float, float, float]:
    """X moved by an odometric step (§4.4): along theta + dtheta/2."""
    x, y, theta = X
    mid = theta + dth / 2
    return x + dS * math.cos(mid), y + dS * math.sin(mid), theta + dth


def step(X: np.ndarray, dS: float, dth: float) -> np.ndarray:
    """X moved by an odometric step (§4.4), as an array."""
    return np.array(moved(tuple(np.asarray(X).tolist()), dS, dth))


def step_jacobian(X: np.ndarray | tuple[float, float, float], dS: float) -> np.ndarray:
    """F = [[1, 0, -dS sin theta], [0, 1, dS cos theta], [0, 0, 1]], the vehicle's own
    (docs/design.md §3.7), so that the stack's covariance is the one its C grows by."""
    theta = float(X[2])
    c, s = math.cos(theta), math.sin(theta)
    return np.array([[1.0, 0.0, -dS * s], [0.0, 1.0, dS * c], [0.0, 0.0, 1.0]])


@dataclass(frozen=True)
class Linearised:
    """An observation linearised over the window: Sigma G^T (3N x m) and its innovation
    covariance S = G Sigma G^T + R (m x m)."""

    SG: np.ndarray
    S: np.ndarray

    @property
    def P(self) -> np.ndarray:
        """Cov(X_now, z) = Sigma_now G^T: 3 x m."""
        return self.SG[-3:, :]


class Instant(NamedTuple):
    """A time of the window: the estimate at or before it and the odometric step from
    that estimate to it (a named tuple: one is made for every reading)."""

    t: float
    index: int  # the window estimate at or before t (its stable index)
    dS: float
    dth: float


class PoseWindow:
    """The vehicle's recent estimates that observations still need, their joint covariance,
    and the Kalman conditioning of observations on them.

    Estimates have stable indices, counted from the first ever added. The window keeps the
    current estimate and those that `retain` names (the ones readings were placed from)
    for at most `span` seconds; dropping the others from the stack is exact (the marginal
    of a Gaussian is its sub-block), so it stays small however long readings wait."""

    def __init__(self, span: float = 8.0) -> None:
        self.span = span
        self.indices: list[int] = []  # stable index of each estimate kept, oldest first
        self.times: list[float] = []
        self.speeds: list[tuple[float, float]] = []  # (v_s, v_theta) of the cycle ending there
        self.X = np.zeros((0, 3))
        self.Sigma = np.zeros((0, 0))
        self.restarts = 0
        self._where: dict[int, int] = {}  # stable index -> position in the stack
        self._next = 0

    def __len__(self) -> int:
        return len(self.times)

    @property
    def last(self) -> int:
        """The stable index of the current estimate."""
        return self.indices[-1]

    @property
    def now(self) -> tuple[np.ndarray, np.ndarray]:
        """The current estimate (X, C)."""
        return self.X[-1].copy(), self.Sigma[-3:, -3:].copy()

    @property
    def current(self) -> np.ndarray:
        """The current estimate's X alone."""
        return self.X[-1].copy()

    def _block(self, index: int) -> slice:
        i = self._where[index]
        return slice(3 * i, 3 * i + 3)

    def holds(self, index: int) -> bool:
        return index in self._where

    def add(self, pose: wire.Pose) -> None:
        """The vehicle's estimate of a new cycle; one at the last instant replaces it, one
        that does not follow from the last restarts the window."""
        XYT = (pose.x, pose.y, pose.theta)
        if self.times and abs(pose.t - self.times[-1]) <= TIME_SLACK:
            self._replace_last(np.array(XYT, dtype=float), np.array(pose.cov, dtype=float))
            return
        if not self.times or pose.t < self.times[-1]:
            self._restart_at(pose)
            return
        dt = pose.t - self.times[-1]
        dS, dth = pose.v_s * dt, pose.v_theta * dt
        last = tuple(self.X[-1].tolist())
        if not _same_pose(moved(last, dS, dth), XYT):
            self._restart_at(pose)
            return
        F = step_jacobian(last, dS)
        cross = F @ self.Sigma[-3:, :]  # Cov(X_new, X_i) = F Cov(X_last, X_i)
        n = self.Sigma.shape[0]
        Sigma = np.empty((n + 3, n + 3))
        Sigma[:n, :n] = self.Sigma
        Sigma[n:, :n] = cross
        Sigma[:n, n:] = cross.T
        Sigma[n:, n:] = pose.cov
        self.Sigma = Sigma
        X = np.empty((n // 3 + 1, 3))
        X[:-1] = self.X
        X[-1] = XYT
        self.X = X
        self._append(pose.t, (pose.v_s, pose.v_theta))
        if self.times[0] < pose.t - self.span:
            self._keep([k for k, t in enumerate(self.times) if t >= pose.t - self.span])

    def _append(self, t: float, speeds: tuple[float, float]) -> None:
        self._where[self._next] = len(self.indices)
        self.indices.append(self._next)
        self.times.append(t)
        self.speeds.append(speeds)
        self._next += 1

    def _replace_last(self, X: np.ndarray, C: np.ndarray) -> None:
        last = self.Sigma[-3:, -3:]  # np.allclose(last, C, atol=1e-12), without its overhead
        if not (_same_pose(self.X[-1], X) and (abs(last - C) <= 1e-12 + 1e-5 * abs(C)).all()):
            self._restart(self.times[-1], X, C, self.speeds[-1])

    def _restart_at(self, pose: wire.Pose) -> None:
        X = np.array([pose.x, pose.y, pose.theta], dtype=float)
        self._restart(pose.t, X, np.array(pose.cov, dtype=float), (pose.v_s, pose.v_theta))

    def _restart(self, t: float, X: np.ndarray, C: np.ndarray, speeds: tuple[float, float]) -> None:
        self.indices, self.times, self.speeds, self._where = [], [], [], {}
        self.X = X.reshape(1, 3)
        self.Sigma = C.copy()
        self._append(t, speeds)
        self.restarts += 1

    def retain(self, indices: set[int]) -> None:
        """Keep only these estimates and the current one."""
        self._keep([k for k, i in enumerate(self.indices) if i in indices])

    def _keep(self, wanted: list[int]) -> None:
        """Keep the estimates at these positions of the stack, and the current one."""
        last = len(self.indices) - 1
        kept = wanted if wanted and wanted[-1] == last else [*wanted, last]
        if len(kept) == len(self.indices):
            return
        rows = _rows(kept)
        self.Sigma = self.Sigma.take(rows, 0).take(rows, 1)  # Sigma[rows][:, rows], faster
        self.X = self.X.take(kept, 0)
        self.indices = [self.indices[k] for k in kept]
        self.times = [self.times[k] for k in kept]
        self.speeds = [self.speeds[k] for k in kept]
        self._where = {i: k for k, i in enumerate(self.indices)}

    def instant(self, t: float) -> Instant | None:
        """The estimate at or before t and the step on to t: the step of the cycle that
        follows the estimate, in proportion; None before the window. Only the cycles since
        the last `retain` are all held, so only their instants are found this way."""
        if not self.times or t < self.times[0] - TIME_SLACK:
            return None
        k = bisect.bisect_right(self.times, t + TIME_SLACK) - 1
        dt = t - self.times[k]
        if dt <= TIME_SLACK:
            return Instant(t, self.indices[k], 0.0, 0.0)
        v_s, v_theta = self.speeds[k + 1] if k + 1 < len(self.times) else self.speeds[k]
        return Instant(t, self.indices[k], v_s * dt, v_theta * dt)

    def estimate(self, index: int) -> np.ndarray:
        """The window's current figures for estimate `index` (x, y, theta)."""
        return self.X[self._where[index]].copy()

    def gained(self, index: int) -> np.ndarray:
        """The covariance of the error the current estimate gained since estimate `index`:
        Cov(e_now - F e_index), F = [[1, 0, -dy], [0, 1, dx], [0, 0, 1]] over the
        displacement between them (a rigid error of the earlier estimate, seen about the
        robot now); the current covariance when `index` is no longer held."""
        now = self._block(self.last)
        if not self.holds(index):
            return self.Sigma[now, now].copy()
        then = self._block(index)
        dx, dy = self.X[-1, :2] - self.X[self._where[index], :2]
        F = np.array([[1.0, 0.0, -dy], [0.0, 1.0, dx], [0.0, 0.0, 1.0]])
        cross = self.Sigma[now, then] @ F.T
        Q = self.Sigma[now, now] - cross - cross.T + F @ self.Sigma[then, then] @ F.T
        return (Q + Q.T) / 2

    def covariance(self, indices: list[int]) -> np.ndarray:
        """The joint covariance of the estimates at these stable indices (3k x 3k)."""
        rows = _rows([self._where[i] for i in indices])
        return self.Sigma.take(rows, 0).take(rows, 1)

    def linearise(self, G: dict[int, np.ndarray], R: np.ndarray) -> Linearised:
        """Sigma G^T and S = G Sigma G^T + R for an observation with Jacobian blocks
        G[index] (m x 3) and noise R, over the window as it stands."""
        m = R.shape[0]
        SG = np.zeros((self.Sigma.shape[0], m))
        for index, block in G.items():
            SG += self.Sigma[:, self._block(index)] @ block.T
        S = R.copy()
        for index, block in G.items():
            S += block @ SG[self._block(index), :]
        return Linearised(SG, (S + S.T) / 2)

    def innovation_covariance(self, G: dict[int, np.ndarray], R: np.ndarray) -> np.ndarray:
        """S = G Sigma G^T + R for an observation with Jacobian blocks G[index] (m x 3)."""
        return self.linearise(G, R).S

    def cross_covariance(self, G: dict[int, np.ndarray]) -> np.ndarray:
        """P = Cov(X_now, z) = Sigma_now G^T: 3 x m."""
        m = next(iter(G.values())).shape[0]
        return self.linearise(G, np.zeros((m, m))).P

    def condition(self, linearised: Linearised, nu: np.ndarray, S_inv: np.ndarray) -> None:
        """Condition the window on an observation linearised over it as it stands (eqs.
        5-7 on the stack), innovation nu, S^-1 as the caller inverted it
        (ronde.perception.small)."""
        gain = linearised.SG @ S_inv  # Sigma G^T S^-1
        dX = gain @ nu
        self.Sigma = self.Sigma - gain @ linearised.SG.T
        self.Sigma = (self.Sigma + self.Sigma.T) / 2
        self.X = self.X + dX.reshape(-1, 3)
        self.X[:, 2] = wrap(self.X[:, 2])

    def sync(self, X: np.ndarray, C: np.ndarray) -> None:
        """The vehicle's own figures for the current estimate after a correction: they
        replace the window's (which differ by rounding alone)."""
        self.X[-1] = X
        self.Sigma[-3:, -3:] = C


def _rows(positions: list[int]) -> list[int]:
    """The rows of the stack that the estimates at these positions take."""
    return [3 * k + j for k in positions for j in range(3)]


def _same_pose(a: Sequence[float], b: Sequence[float]) -> bool:
    return (
        abs(a[0] - b[0]) <= FOLLOW_TOLERANCE
        and abs(a[1] - b[1]) <= FOLLOW_TOLERANCE
        and abs(wrap(a[2] - b[2])) <= FOLLOW_TOLERANCE
    )
