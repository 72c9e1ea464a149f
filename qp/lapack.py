"""LAPACK routines called directly, without scipy.linalg's per-call validation.

scipy's ``cho_factor`` / ``lu_factor`` / ``solveh_banded`` check their inputs on every call, which
dominated the many small solves of the active-set methods; these wrappers call the same LAPACK
routines (``potrf``/``potrs``/``trtrs``, ``getrf``/``getrs``, ``pbtrf``/``pbtrs``/``pbsv``, BLAS ``tbsv``) for
float64 arrays and leave the checking to the caller.
"""
from __future__ import annotations

import numpy as np
import scipy.linalg as sla

__all__ = ["GETRF", "GETRS", "PBSV", "PBTRF", "PBTRS", "TBSV", "cho_factor", "cho_solve", "tri_lower_solve"]

_POTRF, _POTRS, _TRTRS = sla.get_lapack_funcs(("potrf", "potrs", "trtrs"), (np.zeros((1, 1)),))
GETRF, GETRS, PBSV, PBTRF, PBTRS = sla.get_lapack_funcs(("getrf", "getrs", "pbsv", "pbtrf", "pbtrs"),
                                                        (np.zeros((1, 1)),))
(TBSV,) = sla.get_blas_funcs(("tbsv",), (np.zeros((1, 1)),))  # banded triangular solve (BLAS)


def cho_factor(M: np.ndarray) -> np.ndarray:
    """Lower Cholesky factor of a symmetric positive-definite M (LAPACK potrf).

    Raises:
        numpy.linalg.LinAlgError: M is not positive definite.
    """
    c, info = _POTRF(M, lower=1, clean=1, overwrite_a=0)
    if info != 0:
        raise np.linalg.LinAlgError(f"potrf: info {info}")
    return c


def cho_solve(c: np.ndarray, b: np.ndarray) -> np.ndarray:
    """M^-1 b from the lower factor ``c`` of :func:`cho_factor` (LAPACK potrs)."""
    return _POTRS(c, b, lower=1)[0]


def tri_lower_solve(L: np.ndarray, b: np.ndarray) -> np.ndarray:
    """L^-1 b for a lower-triangular L (LAPACK trtrs)."""
    return _TRTRS(L, b, lower=1)[0]
