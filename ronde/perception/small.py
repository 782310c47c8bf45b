"""Closed-form inverses of the small matrices perception corrects with: an innovation
covariance S of one or two dimensions, a pose covariance C of three.

np.linalg spends tens of microseconds per call on a 2x2 or 3x3 matrix checking and
dispatching; the adjugate over the determinant, in plain float arithmetic, is the same
inverse to rounding for the well-conditioned matrices these are, in a few. A singular
matrix (determinant 0, or not finite) has none: `inverse` raises ZeroDivisionError.
"""

from __future__ import annotations

import math

import numpy as np


def inverse(A: np.ndarray) -> np.ndarray:
    """A^-1 for a 1x1, 2x2 or 3x3 matrix: adj(A) / det(A)."""
    n = A.shape[0]
    if n == 1:
        return np.array([[1.0 / float(A[0, 0])]])
    if n == 2:
        (a, b), (c, d) = A.tolist()
        det = _determinant(a * d - b * c)
        return np.array([[d / det, -b / det], [-c / det, a / det]])
    (a, b, c), (d, e, f), (g, h, i) = A.tolist()
    # cofactors of the first row, then the adjugate (the transposed cofactor matrix)
    A0, B0, C0 = e * i - f * h, f * g - d * i, d * h - e * g
    det = _determinant(a * A0 + b * B0 + c * C0)
    return (
        np.array(
            [
                [A0, c * h - b * i, b * f - c * e],
                [B0, a * i - c * g, c * d - a * f],
                [C0, b * g - a * h, a * e - b * d],
            ]
        )
        / det
    )


def quadratic(nu: np.ndarray, S: np.ndarray) -> float:
    """nu^T S^-1 nu for an S of one or two dimensions."""
    if S.shape[0] == 1:
        return float(nu[0]) ** 2 / float(S[0, 0])
    (a, b), (c, d) = S.tolist()
    x, y = float(nu[0]), float(nu[1])
    return (d * x * x - (b + c) * x * y + a * y * y) / _determinant(a * d - b * c)


def _determinant(det: float) -> float:
    if det == 0 or not math.isfinite(det):
        raise ZeroDivisionError("singular matrix")
    return det
