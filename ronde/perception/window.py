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

The vehicle applies a correction some ticks after it was made (a lockstep member's lag,
docs/design.md §1.2), to its estimate of the instant it was made for, and runs its cycles
since again (§4.4-4.5); with a lag longer than perception's cadence, the estimates of the
next batch come before that. So the window keeps the corrections the vehicle has not
answered yet, by the estimate they were made of, with the current estimate as the vehicle
holds it without them (and without those made after): the estimates that come are taken
as the vehicle's figures for that one, and the window's own current estimate is its last
moved by the same step, its covariance grown by the same odometric error (§4.5, the
vehicle's rates read off the estimates it sent), so that it holds what the vehicle will
hold once it has applied them all. The vehicle's answer to a correction (its figures for
the estimate it corrected) is matched to the correction by those figures; when nothing
later is outstanding, the figures replace the window's current estimate (they differ by
rounding alone).

An estimate that does not follow from the vehicle's figures by its step (a ResetPos, a
correction the window did not make, one the vehicle refused) starts the window afresh from
it; corrections still outstanding then will move the vehicle's estimate by what the window
no longer knows, so it is not `settled` until the vehicle has answered them (and the
estimates that come with them start it afresh again).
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


@dataclass
class Unanswered:
    """Corrections made of one estimate that the vehicle has not answered yet: the pose it
    is to answer each with, and the current estimate as the vehicle holds it without them
    and without those made after (X, C)."""

    index: int  # the stable index of the estimate they correct
    expected: list[np.ndarray]  # the corrected pose each gives, in order (X + K Y, §4.2)
    X: np.ndarray
    C: np.ndarray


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
        self.unanswered: list[Unanswered] = []  # oldest first
        self._sent = 0  # corrections made
        self._answers = 0  # answers the vehicle gave
        self._waits_for = 0  # the corrections made before the last restart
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
        held = self.unanswered[0] if self.unanswered else None  # the vehicle's figures
        if not _same_pose(moved(last if held is None else tuple(held.X.tolist()), dS, dth), XYT):
            self._restart_at(pose)
            return
        C_new = np.asarray(pose.cov, dtype=float)
        if held is not None:  # corrections outstanding: the vehicle's step, from the window's
            var_s, var_theta = _step_noise(C_new, held.X, held.C, dS)
            for later in self.unanswered[1:]:
                later.C = grown(later.C, later.X, dS, var_s, var_theta)
                later.X = step(later.X, dS, dth)
            held.X, held.C = np.array(XYT, dtype=float), C_new
            x, y, theta = moved(last, dS, dth)
            XYT = (x, y, wrap(theta))
            C_new = grown(self.Sigma[-3:, -3:], self.X[-1], dS, var_s, var_theta)
        F = step_jacobian(last, dS)
        cross = F @ self.Sigma[-3:, :]  # Cov(X_new, X_i) = F Cov(X_last, X_i)
        n = self.Sigma.shape[0]
        Sigma = np.empty((n + 3, n + 3))
        Sigma[:n, :n] = self.Sigma
        Sigma[n:, :n] = cross
        Sigma[:n, n:] = cross.T
        Sigma[n:, n:] = C_new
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
        """The current estimate again: the same as the vehicle's figures for it, or a
        restart."""
        held = self.unanswered[0] if self.unanswered else None
        X_last, last = (self.X[-1], self.Sigma[-3:, -3:]) if held is None else (held.X, held.C)
        # np.allclose(last, C, atol=1e-12), without its overhead
        if not (_same_pose(X_last, X) and (abs(last - C) <= 1e-12 + 1e-5 * abs(C)).all()):
            self._restart(self.times[-1], X, C, self.speeds[-1])

    def _restart_at(self, pose: wire.Pose) -> None:
        X = np.array([pose.x, pose.y, pose.theta], dtype=float)
        self._restart(pose.t, X, np.array(pose.cov, dtype=float), (pose.v_s, pose.v_theta))

    def _restart(self, t: float, X: np.ndarray, C: np.ndarray, speeds: tuple[float, float]) -> None:
        self.indices, self.times, self.speeds, self._where = [], [], [], {}
        self.X = X.reshape(1, 3)
        self.Sigma = C.copy()
        self.unanswered = []
        self._waits_for = self._sent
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

    def corrected(
        self, X: np.ndarray, C: np.ndarray, gains: Sequence[tuple[np.ndarray, np.ndarray]]
    ) -> None:
        """Corrections (Y, K) of the current estimate, made from (X, C) as it was before
        them, on their way to the vehicle (the window conditioned on them already)."""
        if not gains:
            return
        self._sent += len(gains)
        if not self.unanswered or self.unanswered[-1].index != self.last:
            self.unanswered.append(Unanswered(self.last, [], X.copy(), C.copy()))
        expected = self.unanswered[-1].expected
        for Y, K in gains:  # X := X + K Y, as the vehicle will (§4.2)
            X = X + K @ Y
            X[2] = wrap(float(X[2]))
            expected.append(X)

    def withdraw(self) -> None:
        """The corrections of the current estimate will not be sent after all."""
        if self.unanswered and self.unanswered[-1].index == self.last:
            self._sent -= len(self.unanswered.pop().expected)

    @property
    def settled(self) -> bool:
        """Whether the vehicle has answered every correction made before the window last
        restarted: until then its estimates will still move by them, by what the window no
        longer knows, so that a correction made meanwhile would be of an estimate the
        vehicle will not hold."""
        return self._answers >= self._waits_for

    def answered(self, X: np.ndarray | None, C: np.ndarray | None = None) -> None:
        """The vehicle's answer to a correction: its figures for the estimate corrected, or
        None when it refused it (taken for the oldest outstanding). An answer is the one
        whose figures it gives; the corrections before it are answered too. One that
        answers none is from before a restart, unless only one correction of the current
        estimate is outstanding: the vehicle has refused one of its group, and its figures
        are what it holds. When nothing later is outstanding, the figures replace the
        window's current estimate (which differ by rounding alone)."""
        self._answers += 1
        if not self.unanswered:
            return
        if X is None:
            self._answer(0, 0)
            return
        found = next(
            (
                (g, i)
                for g, group in enumerate(self.unanswered)
                for i, pose in enumerate(group.expected)
                if _same_pose(pose, X)
            ),
            None,
        )
        if found is None:
            alone = self.unanswered[0]
            if len(self.unanswered) > 1 or len(alone.expected) > 1 or alone.index != self.last:
                return
            found = (0, 0)
        group = self.unanswered[found[0]]
        self._answer(*found)
        if not self.unanswered and group.index == self.last and C is not None:
            self.X[-1] = X
            self.Sigma[-3:, -3:] = C

    def _answer(self, g: int, i: int) -> None:
        """Correction i of group g answered, and every one before it."""
        del self.unanswered[:g]
        group = self.unanswered[0]
        del group.expected[: i + 1]
        if not group.expected:
            self.unanswered.pop(0)


def _step_noise(
    C: np.ndarray, X: np.ndarray, C_before: np.ndarray, dS: float
) -> tuple[float, float]:
    """The variances (var_S, var_theta) the vehicle's step added (§4.5): C = F C_before F^T
    + var_S u u^T + diag(0, 0, var_theta), u = (cos theta, sin theta, 0) at X, the pose
    before."""
    F = step_jacobian(X, dS)
    Q = C - F @ C_before @ F.T
    return float(Q[0, 0] + Q[1, 1]), float(Q[2, 2])


def grown(C: np.ndarray, X: np.ndarray, dS: float, var_s: float, var_theta: float) -> np.ndarray:
    """C := F C F^T + var_S u u^T + diag(0, 0, var_theta), the vehicle's step from X (§4.5,
    ronde.vehicle.odometry.predict_covariance), with the variances it added."""
    F = step_jacobian(X, dS)
    c, s = math.cos(float(X[2])), math.sin(float(X[2]))
    Q = np.array([[c * c, c * s, 0.0], [c * s, s * s, 0.0], [0.0, 0.0, 0.0]]) * var_s
    Q[2, 2] = var_theta
    return F @ C @ F.T + Q


def _rows(positions: list[int]) -> list[int]:
    """The rows of the stack that the estimates at these positions take."""
    return [3 * k + j for k in positions for j in range(3)]


def _same_pose(a: Sequence[float], b: Sequence[float]) -> bool:
    return (
        abs(a[0] - b[0]) <= FOLLOW_TOLERANCE
        and abs(a[1] - b[1]) <= FOLLOW_TOLERANCE
        and abs(wrap(a[2] - b[2])) <= FOLLOW_TOLERANCE
    )
