"""The quadratic program as a value: ``min 1/2 x^T P x + q^T x  s.t.  G x <= h,  A x = b``.

A :class:`QuadraticProgram` is checked once, on construction (shapes, finiteness, a symmetric P),
and every backend of :mod:`longtake.qp` reads it; problems (the min-jerk QP (1), the heading
MPC (5)) build one and know nothing of how it is solved.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from .lazy import lazy_module
sp = lazy_module("scipy.sparse")

from .errors import ProblemError

__all__ = ["QuadraticProgram", "Solution"]

_SYM_TOL = 1e-10  # relative asymmetry of P accepted as rounding


def _dense_or_sparse(M, name: str, n_cols: int | None):
    """M as a float CSC matrix or a float ndarray, 2-D, with n_cols columns when given."""
    if M is None:
        return np.zeros((0, n_cols or 0))
    out = sp.csc_matrix(M, dtype=float) if sp.issparse(M) else np.array(M, dtype=float, ndmin=2)
    if out.ndim != 2:
        raise ProblemError(f"{name} must be a matrix, got shape {out.shape}")
    if n_cols is not None and out.shape[1] != n_cols:
        raise ProblemError(f"{name} must have {n_cols} columns (the number of variables), got {out.shape[1]}")
    data = out.data if sp.issparse(out) else out
    if not np.all(np.isfinite(data)):
        raise ProblemError(f"{name} must be finite")
    return out


def _vector(v, name: str, size: int, *, allow_inf: bool = False) -> np.ndarray:
    out = np.zeros(0) if v is None and size == 0 else np.array(v, dtype=float).reshape(-1) if v is not None else None
    if out is None or out.size != size:
        got = "nothing" if v is None else f"{np.size(v)} values"
        raise ProblemError(f"{name} must have {size} values, got {got}")
    bad = np.isnan(out) | (out == -np.inf) | (np.isinf(out) & (not allow_inf))
    if np.any(bad):
        raise ProblemError(f"{name} must be finite{' or +inf' if allow_inf else ''}, got {out[bad][:3]}")
    out.setflags(write=False)
    return out


@dataclass(frozen=True, eq=False)
class QuadraticProgram:
    """``min 1/2 x^T P x + q^T x`` subject to ``G x <= h`` and ``A x = b``.

    Args:
        P: (n, n) symmetric positive semi-definite Hessian (dense or scipy sparse; the full
            matrix, not a triangle).
        q: (n,) linear cost.
        G: (m, n) inequality matrix, or None for none.
        h: (m,) inequality bounds (+inf: a row that never binds), or None with G.
        A: (p, n) equality matrix, or None for none.
        b: (p,) equality right-hand side, or None with A.

    Raises:
        ProblemError: a shape that does not match, a non-finite entry or an asymmetric P.
    """

    P: np.ndarray | sp.csc_matrix
    q: np.ndarray
    G: np.ndarray | sp.csc_matrix | None = None
    h: np.ndarray | None = None
    A: np.ndarray | sp.csc_matrix | None = None
    b: np.ndarray | None = None

    def __post_init__(self) -> None:
        P = _dense_or_sparse(self.P, "P", None)
        n = P.shape[0]
        if P.shape != (n, n):
            raise ProblemError(f"P must be square, got shape {P.shape}")
        asym = abs(P - P.T).max() if n else 0.0
        scale = max(1.0, abs(P).max() if n else 0.0)
        if asym > _SYM_TOL * scale:
            raise ProblemError(f"P must be symmetric (the full matrix), largest |P - P^T| is {asym:.3g}")
        q = _vector(self.q, "q", n)
        if (self.G is None) != (self.h is None):
            raise ProblemError("G and h come together: an inequality constraint needs both")
        if (self.A is None) != (self.b is None):
            raise ProblemError("A and b come together: an equality constraint needs both")
        G = _dense_or_sparse(self.G, "G", n)
        h = _vector(self.h, "h", G.shape[0], allow_inf=True)
        A = _dense_or_sparse(self.A, "A", n)
        b = _vector(self.b, "b", A.shape[0])
        for name, value in (("P", P), ("q", q), ("G", G), ("h", h), ("A", A), ("b", b)):
            if isinstance(value, np.ndarray):
                value.setflags(write=False)
            object.__setattr__(self, name, value)

    @property
    def n(self) -> int:
        """Number of variables."""
        return int(self.P.shape[0])

    @property
    def n_ineq(self) -> int:
        """Number of inequality rows (m)."""
        return int(self.G.shape[0])

    @property
    def n_eq(self) -> int:
        """Number of equality rows (p)."""
        return int(self.A.shape[0])

    def dense(self) -> "QuadraticProgram":
        """The same program with dense matrices."""
        d = (lambda M: M.toarray() if sp.issparse(M) else M)
        return QuadraticProgram(d(self.P), self.q, d(self.G), self.h, d(self.A), self.b)

    def objective(self, x: np.ndarray) -> float:
        """``1/2 x^T P x + q^T x`` at x."""
        x = np.asarray(x, dtype=float)
        return float(0.5 * x @ (self.P @ x) + self.q @ x)

    def violation(self, x: np.ndarray) -> float:
        """Largest violation of a constraint at x (0 when feasible)."""
        x = np.asarray(x, dtype=float)
        gi = np.max(self.G @ x - self.h, initial=0.0)
        ge = np.max(np.abs(self.A @ x - self.b), initial=0.0)
        return float(max(gi, ge, 0.0))


@dataclass(frozen=True)
class Solution:
    """What a backend returns.

    x: (n,) the minimiser.  z: (m,) multipliers of ``G x <= h`` (>= 0).  y: (p,) multipliers of
    ``A x = b``.  active: (m,) bool, the inequality rows of the final working (active) set.
    iterations: the backend's iteration count.  backend: its name.
    """

    x: np.ndarray
    z: np.ndarray
    y: np.ndarray
    active: np.ndarray
    iterations: int
    backend: str
