"""Virtual heading model, Eq. (3), and its discretisations, Eqs. (4), (7) and (8).

The virtual model is the *nominal* closed-loop yaw axis that the NMFC stage (Sec. IV-A,
``control/nmfc.py``) makes the real drone follow. With the NMFC feedback the physical yaw
axis is ``I_zz r_dot = tau_z``, so the nominal model is a design choice, not a plant to fit.
We choose a second-order, heading-set-point model

.. math::

    \\dot\\psi = r, \\qquad
    \\dot r = \\omega_n^2 (u_\\psi - \\psi) - 2 \\zeta \\omega_n r,

state ``x = (psi, r)`` [rad, rad/s], input ``u = u_psi`` [rad] (a heading set-point) and output
``z = (psi, r, r_dot)`` [rad, rad/s, rad/s^2], so that

.. math::

    A = \\begin{pmatrix} 0 & 1 \\\\ -\\omega_n^2 & -2\\zeta\\omega_n \\end{pmatrix},\\;
    B = \\begin{pmatrix} 0 \\\\ \\omega_n^2 \\end{pmatrix},\\;
    C = \\begin{pmatrix} 1 & 0 \\\\ 0 & 1 \\\\ -\\omega_n^2 & -2\\zeta\\omega_n \\end{pmatrix},\\;
    D = \\begin{pmatrix} 0 \\\\ 0 \\\\ \\omega_n^2 \\end{pmatrix}.

Why this model: it is the smallest LTI model whose output contains the three controlled
variables of (5); the acceleration ``r_dot`` depends directly on the input (D != 0), which is
exactly why the paper needs the FOH (6): a zero-order-held ``u`` makes ``r_dot`` (hence the
yaw torque feedforward ``I_zz r_dot``) jump at every MPC instant, a jolt in the video, while the
FOH makes it continuous and piecewise smooth (bounded jerk).

A third-order model (``order = 3``), the paper's form of (3) with state and output
``x = z = (psi, r, r_dot)`` and no feedthrough (D = 0):

.. math::

    \\ddot r = a \\omega_n^2 (u_\\psi - \\psi) - (\\omega_n^2 + 2 \\zeta \\omega_n a) r
               - (a + 2 \\zeta \\omega_n) \\dot r, \\qquad a = \\omega_n,

i.e. the characteristic polynomial (s + omega_n)(s^2 + 2 zeta omega_n s + omega_n^2) (a triple
pole at -omega_n for zeta = 1), unit DC gain. Its *jerk* psi^(3) = r_ddot depends directly on
u, so under the FOH (6) (u continuous, du/dt piecewise constant) the jerk of the heading is
continuous and only its snap steps every T_MPC, whereas the second-order model's jerk
psi^(3) = omega_n^2 (du/dt - r) - 2 zeta omega_n r_dot steps with du/dt. The augmented model (8)
is the same construction for either order.

Default parameters of the second-order model (stated, see ``VirtualModelParams``): ``omega_n = 6 rad/s``,
``zeta = 1`` (critically damped, no overshoot). Its own step response reaches 95 % in 0.79 s;
the MPC shapes the closed-loop response to the ~1 s of Sec. V-A. The NMFC feedback stage is
about 3 times stiffer (``omega_fb = 20 rad/s``, three poles), and a 90 deg step of the set-point asks for a peak
yaw acceleration of ``omega_n^2 pi/2 = 57 rad/s^2`` (0.19 N m on I_zz = 3.34e-3 kg m^2) only if
the set-point itself jumps; the MPC's set-points are smooth, so the torques stay far lower.
``identify_second_order`` fits ``(omega_n, zeta)`` to a logged yaw response (used in the tests
to check that the NMFC-controlled rigid yaw axis follows the nominal model it is given).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.linalg
import scipy.optimize

from ..errors import LongtakeError


class HeadingControlError(LongtakeError, ValueError):
    """Invalid heading-control parameters or inputs (the message names the field and the fix)."""


@dataclass(frozen=True)
class VirtualModelParams:
    """Parameters of the virtual heading model (3).

    omega_n: natural frequency [rad/s]; zeta: damping ratio [-]; order: 2 (state (psi, r),
    r_dot = omega_n^2 (u - psi) - 2 zeta omega_n r, D != 0) or 3 (state (psi, r, r_dot), an extra
    real pole at -omega_n, D = 0; see the module docstring).
    """

    omega_n: float = 6.0
    zeta: float = 1.0
    order: int = 2

    @classmethod
    def third_order(cls, omega_n: float = 8.0, zeta: float = 1.0) -> "VirtualModelParams":
        """The stated third-order model: a triple pole at -8 rad/s (95 % of a step in 0.79 s,
        like the second-order default at 6 rad/s)."""
        return cls(omega_n, zeta, 3)

    def __post_init__(self) -> None:
        if isinstance(self.order, bool) or self.order not in (2, 3):
            raise HeadingControlError(f"order must be 2 or 3 (the virtual model's state dimension), got {self.order!r}")
        object.__setattr__(self, "order", int(self.order))
        if not (np.isfinite(self.omega_n) and self.omega_n > 0.0):
            raise HeadingControlError(f"omega_n must be a positive frequency [rad/s], got {self.omega_n}")
        if not (np.isfinite(self.zeta) and self.zeta > 0.0):
            raise HeadingControlError(f"zeta must be a positive damping ratio, got {self.zeta}")


@dataclass(frozen=True)
class ContinuousModel:
    """Continuous LTI model (3): x' = A x + B u, z = C x + D u."""

    A: np.ndarray
    B: np.ndarray
    C: np.ndarray
    D: np.ndarray

    def __post_init__(self) -> None:
        n = self.A.shape[0]
        if self.A.shape != (n, n) or self.B.shape[0] != n or self.C.shape[1] != n:
            raise HeadingControlError("inconsistent model shapes: A (n,n), B (n,m), C (p,n), D (p,m)")
        if self.D.shape != (self.C.shape[0], self.B.shape[1]):
            raise HeadingControlError("D must be (p, m) with p = rows of C and m = columns of B")


@dataclass(frozen=True)
class DiscreteModel:
    """Discrete LTI model x[k+1] = F x[k] + G u[k], z[k] = C x[k] + D u[k], period dt [s].

    ``hold`` says how the input is held between samples: 'zoh' (Eqs. (4), (7)) or 'foh' (the
    augmented model (8), whose state is (x, u[k-1]) and whose D is zero).
    """

    F: np.ndarray
    G: np.ndarray
    C: np.ndarray
    D: np.ndarray
    dt: float
    hold: str = "zoh"

    @property
    def nx(self) -> int:
        return self.F.shape[0]


def heading_model(params: VirtualModelParams = VirtualModelParams()) -> ContinuousModel:
    """The virtual heading model (3) with z = (psi, r, r_dot), u = u_psi (see module docstring).

    order 2: x = (psi, r), D != 0; order 3: x = z = (psi, r, r_dot), C = I, D = 0.
    """
    w, z = params.omega_n, params.zeta
    if params.order == 3:
        a = w   # the extra real pole
        A = np.array([[0.0, 1.0, 0.0], [0.0, 0.0, 1.0],
                      [-a * w * w, -(w * w + 2.0 * z * w * a), -(a + 2.0 * z * w)]])
        B = np.array([[0.0], [0.0], [a * w * w]])
        return ContinuousModel(A, B, np.eye(3), np.zeros((3, 1)))
    A = np.array([[0.0, 1.0], [-w * w, -2.0 * z * w]])
    B = np.array([[0.0], [w * w]])
    C = np.vstack([np.eye(2), A[1:2, :]])
    D = np.array([[0.0], [0.0], [w * w]])
    return ContinuousModel(A, B, C, D)


def check_rates(t_s: float, n: int) -> float:
    """Validate T_S [s] and the undersampling factor N; return T_MPC = N T_S [s]."""
    if not (np.isfinite(t_s) and t_s > 0.0):
        raise HeadingControlError(f"T_S must be a positive period [s], got {t_s}")
    if int(n) != n or n < 1:
        raise HeadingControlError(f"the undersampling factor N must be a positive integer, got {n}")
    return float(n) * t_s


def zoh_discretise(model: ContinuousModel, dt: float) -> DiscreteModel:
    """ZOH discretisation (7): F = e^{A dt}, G = (int_0^dt e^{A s} ds) B, by one matrix exponential.

    expm([[A, B], [0, 0]] dt) = [[F, G], [0, I]].
    """
    if not (np.isfinite(dt) and dt > 0.0):
        raise HeadingControlError(f"discretisation period must be positive [s], got {dt}")
    n, m = model.B.shape
    M = np.zeros((n + m, n + m))
    M[:n, :n] = model.A
    M[:n, n:] = model.B
    E = scipy.linalg.expm(M * dt)
    return DiscreteModel(E[:n, :n], E[:n, n:], model.C.copy(), model.D.copy(), float(dt), "zoh")


def undersampled_zoh(model: ContinuousModel, t_s: float, n: int = 20) -> DiscreteModel:
    """Undersampled ZOH model (4) at T_MPC = N T_S: u held constant over each T_MPC.

    F_MPC = F^N, G_MPC = sum_{i<N} F^{N-1-i} G (the exact ZOH at T_MPC, built from (7)).
    """
    t_mpc = check_rates(t_s, n)
    fast = zoh_discretise(model, t_s)
    F_N = np.linalg.matrix_power(fast.F, n)
    G_sum = sum(np.linalg.matrix_power(fast.F, n - 1 - i) @ fast.G for i in range(n))
    return DiscreteModel(F_N, G_sum, model.C.copy(), model.D.copy(), t_mpc, "zoh")


def initial_state(params: VirtualModelParams, psi0: float = 0.0, r0: float = 0.0,
                  r_dot0: float = 0.0) -> np.ndarray:
    """State of the virtual model of params.order at heading psi0 [rad], rate r0 [rad/s] and
    (order 3) acceleration r_dot0 [rad/s^2]; order 2 drops r_dot0 (set by u through D)."""
    if params.order == 3:
        return np.array([psi0, r0, r_dot0], dtype=float)
    return np.array([psi0, r0], dtype=float)


def foh_input_matrices(fast: DiscreteModel, n: int) -> tuple[np.ndarray, np.ndarray]:
    """The two input sums of (8): sum (1 - i/N) F^{N-1-i} G and sum (i/N) F^{N-1-i} G."""
    G_prev = np.zeros_like(fast.G)
    G_curr = np.zeros_like(fast.G)
    for i in range(n):
        Fi = np.linalg.matrix_power(fast.F, n - 1 - i) @ fast.G
        G_prev += (1.0 - i / n) * Fi
        G_curr += (i / n) * Fi
    return G_prev, G_curr


def undersampled_foh(model: ContinuousModel, t_s: float, n: int = 20) -> DiscreteModel:
    """Augmented undersampled FOH model (8) at T_MPC = N T_S.

    State x~[k] = (x[kN], u_MPC[k-1]); F_MPC = [[F^N, sum (1-i/N) F^{N-1-i} G], [0, 0]],
    G_MPC = [[sum (i/N) F^{N-1-i} G], [I]], C_MPC = (C D), D_MPC = 0: the output at the MPC
    instant k is z_S[kN] = C x_S[kN] + D u_S[kN] with u_S[kN] = u_MPC[k-1] by (6).
    """
    t_mpc = check_rates(t_s, n)
    fast = zoh_discretise(model, t_s)
    nx, m = fast.G.shape
    G_prev, G_curr = foh_input_matrices(fast, n)
    F_mpc = np.zeros((nx + m, nx + m))
    F_mpc[:nx, :nx] = np.linalg.matrix_power(fast.F, n)
    F_mpc[:nx, nx:] = G_prev
    G_mpc = np.vstack([G_curr, np.eye(m)])
    C_mpc = np.hstack([model.C, model.D])
    D_mpc = np.zeros((model.C.shape[0], m))
    return DiscreteModel(F_mpc, G_mpc, C_mpc, D_mpc, t_mpc, "foh")


def foh_interpolate(u_prev: float, u_curr: float, n: int) -> np.ndarray:
    """FOH (6): u_S[kN + i] = (1 - i/N) u_MPC[k-1] + (i/N) u_MPC[k], i = 0..N-1."""
    i = np.arange(n)
    return (1.0 - i / n) * u_prev + (i / n) * u_curr


def simulate_discrete(model: DiscreteModel, x0: np.ndarray, u: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Simulate a discrete model: returns states x[0..L] (L+1, nx) and outputs z[0..L-1] (L, p)."""
    u = np.asarray(u, dtype=float).reshape(len(u), -1)
    x = np.empty((len(u) + 1, model.nx))
    x[0] = x0
    for k in range(len(u)):
        x[k + 1] = model.F @ x[k] + model.G @ u[k]
    z = x[:-1] @ model.C.T + u @ model.D.T
    return x, z


def identify_second_order(t: np.ndarray, u: np.ndarray, psi: np.ndarray,
                          guess: VirtualModelParams = VirtualModelParams()) -> VirtualModelParams:
    """Fit (omega_n, zeta) of (3) to a logged yaw response psi(t) [rad] to a set-point u(t) [rad].

    The model order is guess.order (2 by default).

    ``t`` must be uniformly sampled; u is treated as held between samples (ZOH). Least squares
    on the heading, starting from rest at psi[0].
    """
    t = np.asarray(t, dtype=float)
    u = np.asarray(u, dtype=float)
    psi = np.asarray(psi, dtype=float)
    if not (t.shape == u.shape == psi.shape) or t.ndim != 1 or len(t) < 10:
        raise HeadingControlError("identify_second_order needs 1-D t, u, psi of equal length (>= 10 samples)")
    dt = np.diff(t)
    if not np.allclose(dt, dt[0], rtol=1e-6, atol=1e-12):
        raise HeadingControlError("identify_second_order needs uniformly sampled t")

    def residual(p: np.ndarray) -> np.ndarray:
        params = VirtualModelParams(float(np.exp(p[0])), float(np.exp(p[1])), guess.order)
        disc = zoh_discretise(heading_model(params), float(dt[0]))
        x0 = np.zeros(disc.nx)
        x0[0] = psi[0]
        x, _ = simulate_discrete(disc, x0, u[:-1])
        return x[:, 0] - psi

    sol = scipy.optimize.least_squares(residual, np.log([guess.omega_n, guess.zeta]), method="lm")
    return VirtualModelParams(float(np.exp(sol.x[0])), float(np.exp(sol.x[1])), guess.order)
