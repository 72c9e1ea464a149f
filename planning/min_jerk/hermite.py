"""The quintic Hermite basis of QP (1)'s knot variables (Sec. III-A): segment s is the quintic
joining the position, velocity and acceleration of knot s to those of knot s + 1, its exact
jerk cost a quadratic form in them, its positions linear in them."""
from __future__ import annotations

import numpy as np

from ..polynomial import PiecewisePolynomial, hermite_matrices, quintic_hermite_matrix

__all__ = ["hermite_jerk_hessians", "hermite_position_weights", "trajectory_from_knots"]


def _jerk_gram_unit() -> np.ndarray:
    """6x6 Hessian of int_0^1 j^2 in the Hermite variables (p0, v0, a0, p1, v1, a1), T = 1."""
    M = quintic_hermite_matrix(1.0)
    # j(tau) = 6 c3 + 24 c4 tau + 60 c5 tau^2; Gram of (6, 24 tau, 60 tau^2) on [0, 1]
    f = np.array([6.0, 24.0, 60.0])
    G = np.zeros((6, 6))
    for m in range(3):
        for n in range(3):
            G[3 + m, 3 + n] = f[m] * f[n] / (m + n + 1)
    return M.T @ G @ M


_H_UNIT = _jerk_gram_unit()


def hermite_jerk_hessians(durations: np.ndarray) -> np.ndarray:
    """(S, 6, 6) exact jerk-cost Hessians per segment and axis, Eq. (1): int_0^T j^2 = s^T H s.

    By time scaling, ``H(T) = D H(1) D / T^5`` with ``D = diag(1, T, T^2, 1, T, T^2)``.
    """
    T = np.asarray(durations, dtype=float).reshape(-1)
    D = np.empty((T.size, 6))
    D[:, 0] = D[:, 3] = 1.0
    D[:, 1] = D[:, 4] = T
    D[:, 2] = D[:, 5] = T**2
    return D[:, :, None] * _H_UNIT[None] * D[:, None, :] / T[:, None, None] ** 5


def hermite_position_weights(tau: np.ndarray, durations: np.ndarray, M: np.ndarray | None = None) -> np.ndarray:
    """(C, 6) weights w with p(tau) = w . (p0, v0, a0, p1, v1, a1) on a segment of given duration.

    M: the (C, 6, 6) ``hermite_matrices(durations)`` when the caller has them."""
    tau = np.asarray(tau, dtype=float).reshape(-1)
    M = hermite_matrices(durations) if M is None else M
    powers = tau[:, None] ** np.arange(6)[None, :]
    return np.einsum("ck,ckj->cj", powers, M)


def trajectory_from_knots(x: np.ndarray, durations: np.ndarray,
                          M: np.ndarray | None = None) -> tuple[PiecewisePolynomial, np.ndarray]:
    """Quintic-Hermite trajectory (and its (S, 3, 6) coefficients) from the full knot vector
    (M: ``hermite_matrices(durations)`` when the caller has them)."""
    T = np.asarray(durations, dtype=float)
    K = T.size + 1
    X = x.reshape(K, 3, 3)  # knot, deriv, axis
    loc = np.concatenate([X[:-1], X[1:]], axis=1)  # (S, 6, 3)
    coef = np.einsum("sij,sja->sai", hermite_matrices(T) if M is None else M, loc)
    return PiecewisePolynomial(T, coef), coef
