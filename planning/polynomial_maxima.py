"""Exact maxima of batches of polynomials on intervals (beside :mod:`.polynomial`, the trajectory type).

Limits are checked in continuous time (docs/design.md, "Key decisions"): ``||v(t)||^2``,
``||a(t) + lambda (v(t) - v_wind)||^2``, ``||j(t)||^2`` and a corridor's squared distance are
polynomials on each segment, so their maxima are at a segment end or at a real root of the
derivative. :func:`batch_poly_max` finds them for many segments at once (companion-matrix
eigenvalues), skipping the segments whose Bernstein coefficients already certify the answer.
"""
from __future__ import annotations

import functools
import math

import numpy as np

__all__ = ["SCREEN_MIN_ROWS", "batch_poly_max", "bernstein_matrix", "kinematic_maxima", "squared_norm_coeffs"]


@functools.lru_cache(maxsize=None)
def bernstein_matrix(K: int) -> np.ndarray:
    """(K, K) B with ``b = B a``: the Bernstein coefficients on [0, 1] of the power coefficients a."""
    B = np.zeros((K, K))
    for j in range(K):
        for k in range(j + 1):
            B[j, k] = math.comb(j, k) / math.comb(K - 1, k)
    return B


SCREEN_MIN_ROWS = 64  # batches smaller than this skip the Bernstein screen (its own calls cost more there)


def batch_poly_max(coeffs: np.ndarray, durations: np.ndarray, *, interior: bool = False, screen: bool = True):
    """Exact maxima of S scalar polynomials (rows of ``coeffs``, lowest order first) on [0, T_s].

    Vectorised version of :func:`.polynomial.poly_max_on_interval`: in the scaled time ``sigma = tau / T``
    the candidates are both ends and the real parts of all roots of the derivative (eigenvalues
    of the companion matrices), clipped to [0, 1]. Every candidate is a point of the interval
    and is evaluated exactly, so the result is never above the true maximum and equals it up to
    the (second-order) effect of the roots' rounding. Returns ``(values, argmax_tau)``; with
    ``interior``, also the largest value at the derivative's real roots strictly inside the
    interval (the largest interior local maximum; -inf where there is none).
    screen: rows whose Bernstein coefficients certify the maximum at an end (or, with
    ``interior``, a monotone polynomial) skip the root-finding (the same results; False, or a
    batch of fewer than ``SCREEN_MIN_ROWS`` rows: every row by its roots).
    """
    c = np.asarray(coeffs, dtype=float)
    T = np.asarray(durations, dtype=float).reshape(-1)
    S, K = c.shape
    cs = c * T[:, None] ** np.arange(K)[None, :]
    if screen and K > 2 and S >= SCREEN_MIN_ROWS:
        # the convex-hull property of the Bernstein form on [0, 1]: where every Bernstein
        # coefficient is at most the larger end value, the maximum is that end value; where
        # they are monotone, so is the polynomial (no interior critical point). Such rows need
        # no root-finding; the others are solved exactly below.
        B = cs @ bernstein_matrix(K).T
        ends = np.maximum(B[:, 0], B[:, -1])
        if interior:
            D = np.diff(B, axis=1)
            easy = np.all(D >= 0.0, axis=1) | np.all(D <= 0.0, axis=1)
        else:
            easy = np.max(B[:, 1:-1], axis=1) <= ends
        if np.any(easy):
            hard = np.flatnonzero(~easy)
            e = np.flatnonzero(easy)
            p1 = np.sum(cs[e], axis=1)  # p(1) in the scaled time
            top = np.where(p1 > cs[e, 0], p1, cs[e, 0])
            val = np.empty(S)
            arg = np.empty(S)
            val[e] = top
            arg[e] = np.where(p1 > cs[e, 0], T[e], 0.0)
            inn = np.full(S, -np.inf)
            if hard.size:
                res = batch_poly_max(c[hard], T[hard], interior=interior, screen=False)
                val[hard], arg[hard] = res[0], res[1]
                if interior:
                    inn[hard] = res[2]
            return (val, arg, inn) if interior else (val, arg)
    cands = [np.zeros((S, 1)), np.ones((S, 1))]
    if K > 2:
        d = cs[:, 1:] * np.arange(1, K)[None, :]  # derivative, degree K - 2
        scale = abs(d).max(axis=1, keepdims=True)
        scale[scale == 0] = 1.0
        d = d / scale
        n = d.shape[1] - 1
        lead = d[:, -1].copy()
        tiny = np.abs(lead) < 1e-12
        lead[tiny] = 1e-12  # a (near) degree drop becomes a far-away spurious root
        comp = np.zeros((S, n, n))
        if n > 1:
            idx = np.arange(n - 1)
            comp[:, idx + 1, idx] = 1.0
        comp[:, :, -1] = -d[:, :-1] / lead[:, None]
        roots = _eigvals(comp)
        cands.append(np.minimum(np.maximum(roots.real, 0.0), 1.0))  # np.clip's numbers
    sig = np.concatenate(cands, axis=1)
    vals = np.zeros_like(sig)
    for k in range(K - 1, -1, -1):
        vals = vals * sig + cs[:, k : k + 1]
    i = vals.argmax(axis=1)
    r = np.arange(S)
    if not interior:
        return vals[r, i], sig[r, i] * T
    inner = np.full(S, -np.inf)
    if K > 2:
        rv = roots.real
        ok = (rv > 1e-9) & (rv < 1.0 - 1e-9) & (abs(roots.imag) <= 1e-7 * np.maximum(1.0, abs(rv)))
        if ok.any():
            inner = np.where(ok, vals[:, 2:], -np.inf).max(axis=1)
    return vals[r, i], sig[r, i] * T, inner


def squared_norm_coeffs(q: np.ndarray) -> np.ndarray:
    """(S, 2K-1) coefficients of ||q(t)||^2 for vector polynomials q (S, 3, K)."""
    S, _, K = q.shape
    out = np.zeros((S, 2 * K - 1))
    for m in range(K):
        out[:, m : m + K] += np.einsum("sa,sak->sk", q[:, :, m], q)
    return out


_ARANGE = np.arange(16)
_ARANGE.setflags(write=False)


@functools.lru_cache(maxsize=None)
def _companion_template(n: int) -> np.ndarray:
    """(n, n) the companion matrix's fixed part: ones below the diagonal (read only)."""
    C = np.zeros((n, n))
    if n > 1:
        C[np.arange(1, n), np.arange(n - 1)] = 1.0
    C.setflags(write=False)
    return C


def _private_eigvals():
    """numpy's own gufunc behind ``np.linalg.eigvals`` (the same LAPACK geev, without its Python
    checks), or None where this numpy has no such private function or it does not give a probe's
    known eigenvalues as complex numbers (another layout, name or signature: the public function)."""
    try:
        from numpy.linalg import _umath_linalg

        gufunc = _umath_linalg.eigvals
        probe = np.array([[[2.0, 1.0], [1.0, 3.0]], [[0.0, -1.0], [1.0, 0.0]]])  # a real pair, a complex pair
        known = np.array([[(5.0 - math.sqrt(5.0)) / 2.0, (5.0 + math.sqrt(5.0)) / 2.0], [-1j, 1j]])
        w = gufunc(probe, signature="d->D")
        if isinstance(w, np.ndarray) and w.dtype == np.complex128 and w.shape == known.shape \
                and np.allclose(np.sort_complex(w), known, rtol=0.0, atol=1e-12):
            return gufunc
    except (ImportError, AttributeError, TypeError, ValueError):
        pass
    return None


_EIGVALS = _private_eigvals()


def _eigvals(a: np.ndarray, finite: bool = False) -> np.ndarray:
    """Eigenvalues of the finite real matrices ``a`` (R, n, n): ``np.linalg.eigvals``'s numbers
    (complex; real where all are when that function answers: without the private gufunc, or where
    the gufunc's are not all finite: no convergence, and that function raises). finite: the
    caller has checked that ``a`` is finite."""
    if _EIGVALS is not None and (finite or np.isfinite(a).all()):
        w = _EIGVALS(a, signature="d->D")
        if np.isfinite(w).all():
            return w
    return np.linalg.eigvals(a)


def _derivative_roots(d: np.ndarray, finite: bool = False) -> np.ndarray:
    """Roots (complex) of each row of ``d`` (R, n + 1), the derivative in
    scaled time normalised by its largest |coefficient|: the eigenvalues of the companion matrices, a
    (near) degree drop (|leading| < 1e-12) made a far-away spurious root (the construction of
    :func:`batch_poly_max`). finite: the caller has checked that ``d`` is finite (so are the
    companions: |d| <= 1 over |leading| >= 1e-12)."""
    lead = d[:, -1]
    lead = np.where(np.abs(lead) < 1e-12, 1e-12, lead)
    n = d.shape[1] - 1
    comp = np.repeat(_companion_template(n)[None], d.shape[0], axis=0)
    np.divide(d[:, :-1], -lead[:, None], out=comp[:, :, -1])  # -d / lead, exactly
    return _eigvals(comp, finite)


def _squared_norm(q: np.ndarray) -> np.ndarray:
    """:func:`squared_norm_coeffs` in fewer array operations, the same sums in the same order
    (bit for bit): the products ``q_m q_k`` summed over the axes, then each coefficient
    ``sum_m (q_m . q_{n-m})`` accumulated in m's order, through a skewed view."""
    R, _, K = q.shape
    z = np.zeros((R, K, 2 * K))
    z[:, :, :K] = (q[:, :, :, None] * q[:, :, None, :]).sum(axis=1)
    return z.reshape(R, 2 * K * K)[:, : K * (2 * K - 1)].reshape(R, K, 2 * K - 1).sum(axis=1)


@functools.lru_cache(maxsize=None)
def _derivative_factors(K: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The factors of the first three derivatives' coefficients of a polynomial of K coefficients
    (k, k (k - 1), k (k - 1) (k - 2) for the coefficient k; read only)."""
    out = (np.arange(1, K), (np.arange(2, K) * np.arange(1, K - 1)).astype(float),
           (np.arange(3, K) * np.arange(2, K - 1) * np.arange(1, K - 2)).astype(float))
    for a in out:
        a.setflags(write=False)
    return out


def kinematic_maxima(coeffs: np.ndarray, durations: np.ndarray, drag: float, wind: np.ndarray | None = None,
                     *, screen: bool = True) -> np.ndarray:
    """(6, S) the exact maxima on each segment of the position polynomials ``coeffs`` (S, 3, K)
    (lowest order first, local time) over [0, T_s]: ``||v||``, ``||a + drag (v - wind)||``,
    ``||j||``, ``max v_z``, ``max -v_z`` (each at least 0), and the largest value of ``||v||`` at a
    critical point strictly inside the segment (0 where it has none), the limits of (2).

    The answers of :func:`batch_poly_max` on :func:`squared_norm_coeffs` of each quantity (and the
    signed vertical speed), bit for bit, for the whole family at once: one companion eigenvalue
    call for the two degree-8 squared norms (speed, acceleration), one for the degree-4 ones
    (jerk; v_z, whose roots also give min v_z), one Horner evaluation of every candidate. A batch
    of at least ``SCREEN_MIN_ROWS`` rows per family (and ``screen``) goes family by family
    through :func:`batch_poly_max`, whose Bernstein screen then skips the certified rows.
    """
    c = np.asarray(coeffs, dtype=float)
    T = np.asarray(durations, dtype=float).reshape(-1)
    S, _, K = c.shape
    f1, f2, f3 = _derivative_factors(K)
    vc = c[:, :, 1:] * f1
    ac = drag * vc
    ac[:, :, : K - 2] += c[:, :, 2:] * f2
    if wind is not None and drag != 0.0:
        ac[:, :, 0] -= drag * np.asarray(wind, dtype=float)
    jc = c[:, :, 3:] * f3
    vz = vc[:, 2]
    out = np.empty((6, S))
    if screen and 3 * S >= SCREEN_MIN_ROWS:
        top, _, inner = batch_poly_max(squared_norm_coeffs(vc), T, interior=True)
        out[0], out[5] = top, inner
        out[1] = batch_poly_max(squared_norm_coeffs(ac), T)[0]
        low = batch_poly_max(np.concatenate([squared_norm_coeffs(jc), vz, -vz]), np.tile(T, 3))[0].reshape(3, -1)
        out[2], out[3:5] = low[0], low[1:]
        np.sqrt(np.maximum(out[:3], 0.0), out=out[:3])
        np.maximum(out[3:5], 0.0, out=out[3:5])
        np.sqrt(np.maximum(out[5], 0.0), out=out[5])
        return out
    if K != 6:
        raise ValueError(f"kinematic_maxima needs quintic segments (6 coefficients), got {K}")
    ka, kb = 2 * K - 3, K - 1  # coefficients: squared speed and acceleration 9; squared jerk and v_z 5
    # the speed, acceleration and jerk polynomials side by side (the jerk's 3 coefficients padded
    # with zeros to 5): one squared norm for the three (its padded products are zeros, which
    # leave every sum as it was; the jerk's columns past 5 are set to 0 as they were)
    q = np.empty((3 * S, 3, K - 1))
    q[:S], q[S : 2 * S], q[2 * S :, :, :3], q[2 * S :, :, 3:] = vc, ac, jc, 0.0
    cs = np.empty((4 * S, ka))
    cs[: 3 * S] = _squared_norm(q)
    cs[2 * S : 3 * S, kb:] = 0.0
    cs[3 * S :, :kb] = vz
    cs[3 * S :, kb:] = 0.0
    cs.reshape(4, S, ka)[:] *= (T[:, None] ** _ARANGE[:ka])[None]
    d = cs[:, 1:] * _ARANGE[1:ka]
    scale = abs(d).max(axis=1, keepdims=True)
    scale[scale == 0] = 1.0
    d /= scale
    finite = bool(np.isfinite(d).all())  # the companions' check, once for both families
    ra = _derivative_roots(d[: 2 * S], finite)
    rb = _derivative_roots(d[2 * S :, : kb - 1], finite)
    sig = np.zeros((4 * S, ka))
    sig[:, 1] = 1.0
    # the roots' real parts clipped to [0, 1] (np.clip's numbers: max, then min)
    np.minimum(np.maximum(ra.real, 0.0, out=sig[: 2 * S, 2:]), 1.0, out=sig[: 2 * S, 2:])
    np.minimum(np.maximum(rb.real, 0.0, out=sig[2 * S :, 2:kb]), 1.0, out=sig[2 * S :, 2:kb])  # the rest: copies of the end 0
    vals = np.zeros_like(sig)
    for k in range(ka - 1, -1, -1):
        vals *= sig
        vals += cs[:, k : k + 1]
    top = vals.max(axis=1)
    out[:3] = top[: 3 * S].reshape(3, S)
    out[3] = top[3 * S :]
    out[4] = -vals[3 * S :].min(axis=1)
    rv = ra.real[:S]
    # batch_poly_max's test, 1e-7 max(1, |rv|) = 1e-7 where rv lies inside (0, 1)
    ok = (rv > 1e-9) & (rv < 1.0 - 1e-9) & (abs(ra.imag[:S]) <= 1e-7)
    out[5] = np.where(ok, vals[:S, 2:], -np.inf).max(axis=1)
    np.maximum(out, 0.0, out=out)  # each at least 0 (the interior speed's -inf where it has none)
    np.sqrt(out[:3], out=out[:3])
    np.sqrt(out[5], out=out[5])
    return out
