"""Monte Carlo consistency of a state estimator: ANEES at well-separated instants against
Bonferroni-corrected chi-square bounds.

For a consistent estimator the NEES e^T C^-1 e of one run at one instant, e the error of
the estimate and C its covariance, is chi-square with n = dim(e) degrees of freedom, and
its sum over N independent runs is chi-square with n N. The ANEES (that sum over N) at each
of M instants is tested two-sided at level alpha / M: by the union bound, a consistent
estimator passes at all M with probability at least 1 - alpha, however correlated the
instants are. Instants well apart keep the test sharp. A covariance f times too large or
too small scales every NEES by 1 / f; `power` gives the probability that one instant then
falls outside its band, a lower bound on the probability that such an estimator fails.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.stats import chi2


def nees(error: np.ndarray, covariance: np.ndarray) -> float:
    """e^T C^-1 e."""
    return float(error @ np.linalg.solve(covariance, error))


def band(dof: int, runs: int, instants: int, alpha: float) -> tuple[float, float]:
    """The two-sided bounds on ANEES over `runs` runs at one of `instants` instants, each
    instant at level alpha / instants: chi2 quantiles of dof x runs, divided by runs."""
    level = alpha / instants
    total = dof * runs
    return chi2.ppf(level / 2, total) / runs, chi2.ppf(1 - level / 2, total) / runs


def power(scale: float, dof: int, runs: int, instants: int, alpha: float) -> float:
    """The probability that one instant's ANEES falls outside its band when every NEES is
    `scale` times a consistent estimator's (its covariance 1 / scale times the right one)."""
    low, high = band(dof, runs, instants, alpha)
    total = dof * runs
    inside = chi2.cdf(high * runs / scale, total) - chi2.cdf(low * runs / scale, total)
    return float(1 - inside)


@dataclass(frozen=True)
class Verdict:
    """ANEES at each instant against its band."""

    anees: np.ndarray  # one per instant
    low: float
    high: float
    runs: int
    dof: int
    alpha: float

    @property
    def passed(self) -> bool:
        return bool(np.all((self.anees >= self.low) & (self.anees <= self.high)))

    def __str__(self) -> str:
        values = ", ".join(f"{value:.2f}" for value in self.anees)
        outcome = "inside" if self.passed else "NOT all inside"
        return (
            f"ANEES [{values}] {outcome} [{self.low:.2f}, {self.high:.2f}]"
            f" ({self.runs} runs, {len(self.anees)} instants, alpha {self.alpha:g})"
        )


def anees_test(nees_values: np.ndarray, dof: int, alpha: float = 0.05) -> Verdict:
    """The criterion on NEES of shape (runs, instants): ANEES at every instant inside its
    Bonferroni-corrected band. A consistent estimator passes with probability >= 1 - alpha."""
    values = np.asarray(nees_values, dtype=float)
    if values.ndim != 2 or values.shape[0] < 1 or values.shape[1] < 1:
        raise ValueError(f"NEES must be an array of runs x instants, got shape {values.shape}")
    runs, instants = values.shape
    low, high = band(dof, runs, instants, alpha)
    return Verdict(values.mean(axis=0), low, high, runs, dof, alpha)
