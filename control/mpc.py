"""Model predictive control of the virtual heading model, Eq. (5), Sec. IV-C and IV-D.

The MPC minimises (5),

.. math::

    J[k] = \\sum_{i=1}^{H_p} \\| z^{ref}[k+i] - \\hat z[k+i|k] \\|_Q^2
         + \\sum_{i=0}^{H_u-1} \\| u[k+i] - u[k+i-1] \\|_R^2,

with Q = diag(mu_psi, mu_r, mu_rdot), R = mu_u, u held after the control horizon. The
prediction model is selected by ``variant``:

* ``'foh'``: the augmented undersampled FOH model (8) at T_MPC = N T_S (the paper);
* ``'zoh'``: the undersampled ZOH model (4) at T_MPC (the baseline the paper rejects);
* ``'full_rate'``: the ZOH model (7) at T_S with the same horizons *in seconds*
  (H_p N and H_u N steps), weights rescaled so that the cost is the same integral
  (Q unchanged, mu_u N^2: a ramp of slope s costs the same per second in both).

Index alignment: (5) in the paper compares z^ref[k+i] with \\hat z[k+i-1|k] because the ZOH
output (4) has a feedthrough D u[k+i-1]. We compare the predicted outputs at the *same* instants
as the references, \\hat z[k+i|k], i = 1..H_p, for every variant: for (8), whose output at k+i
depends on u up to k+i-1 (D_MPC = 0), this is the alignment (5) intends; for (4) the output
z[k+i] = C x[k+i] + D u[k+i] is the value just after the hold switches. The decision variables
are the increments dU = (du[k], ..., du[k+H_u-1]).

Build apart from solve: ``prediction_matrices`` and ``oversampled_matrices`` are pure
functions; ``HeadingMPC`` holds the precomputed gain or the QP solver (a DAQP workspace,
:mod:`longtake.qp.daqp_backend`: set up once, then only ``update(f=, lower=, upper=)``-ed, its
working set carried over from the last solve). Constraints (``HeadingConstraints``) bound the yaw
rate (the vehicle's and the camera rate limit, the paper's future work) and the yaw acceleration
on the *oversampled* output, i.e. at every T_S instant of the horizon, not only at the MPC
instants.
"""
from __future__ import annotations

import json
from dataclasses import asdict, dataclass, field, replace

import numpy as np

from longtake.qp.daqp_backend import DaqpWorkspace
from longtake.control.virtual_model import (
    DiscreteModel,
    HeadingControlError,
    VirtualModelParams,
    check_rates,
    heading_model,
    undersampled_foh,
    undersampled_zoh,
    zoh_discretise,
)

VARIANTS = ("foh", "zoh", "full_rate")
#: the longest prediction horizon [MPC steps]: 10 s of preview at T_MPC = 0.1 s, several times the
#: paper's grid (6-15); the prediction matrices grow as hp^2 and the full-rate MPC's as (N hp)^2
HP_MAX = 100


@dataclass(frozen=True)
class MPCSettings:
    """Heading MPC settings.

    hp, hu: prediction and control horizons [MPC steps of T_MPC]; mu_psi [1/rad^2],
    mu_r [s^2/rad^2], mu_rdot [s^4/rad^2]: output weights Q; mu_u [1/rad^2]: weight R on the
    increments of u_psi; n: undersampling factor N; t_s: control step T_S [s]; variant: one of
    VARIANTS; model: the virtual model (3) (its ``order``, 2 or 3, defaults to 2 when a stored
    settings dict has none: older files load unchanged).
    """

    hp: int = 10
    hu: int = 3
    mu_psi: float = 1.0
    mu_r: float = 0.1
    mu_rdot: float = 1e-3
    mu_u: float = 1.0
    n: int = 20
    t_s: float = 0.005
    variant: str = "foh"
    model: VirtualModelParams = field(default_factory=VirtualModelParams)

    def __post_init__(self) -> None:
        check_rates(self.t_s, self.n)
        if int(self.hp) != self.hp or not 1 <= self.hp <= HP_MAX:
            raise HeadingControlError(f"hp must be a whole number of MPC steps in [1, {HP_MAX}], got {self.hp}")
        if int(self.hu) != self.hu or not 1 <= self.hu <= self.hp:
            raise HeadingControlError(f"hu must be an integer in [1, hp={self.hp}], got {self.hu}")
        for name in ("mu_psi", "mu_r", "mu_rdot"):
            v = getattr(self, name)
            if not (np.isfinite(v) and v >= 0.0):
                raise HeadingControlError(f"{name} must be a finite non-negative weight, got {v}")
        if not (np.isfinite(self.mu_u) and self.mu_u > 0.0):
            raise HeadingControlError(f"mu_u must be a positive weight, got {self.mu_u}")
        if self.variant not in VARIANTS:
            raise HeadingControlError(f"unknown MPC variant {self.variant!r}: choose one of {VARIANTS}")
        if isinstance(self.model, dict):
            object.__setattr__(self, "model", VirtualModelParams(**self.model))
        if not isinstance(self.model, VirtualModelParams):
            raise HeadingControlError(f"model must be the virtual model's parameters (a mapping), got {self.model!r}")

    @property
    def t_mpc(self) -> float:
        """T_MPC = N T_S [s]."""
        return self.n * self.t_s

    def with_variant(self, variant: str) -> "MPCSettings":
        return replace(self, variant=variant)

    def to_dict(self) -> dict:
        return asdict(self)

    @classmethod
    def from_dict(cls, d: dict) -> "MPCSettings":
        if not isinstance(d, dict):
            raise HeadingControlError(f"expected a mapping of MPC settings, got {type(d).__name__}")
        d = dict(d)
        known = {f for f in cls.__dataclass_fields__}
        unknown = set(d) - known
        if unknown:
            raise HeadingControlError(f"unknown MPC settings fields {sorted(unknown)}; known: {sorted(known)}")
        if "model" in d and isinstance(d["model"], dict):
            d["model"] = VirtualModelParams(**d["model"])
        return cls(**d)

    def to_json(self) -> str:
        return json.dumps(self.to_dict(), indent=2)


@dataclass(frozen=True)
class HeadingConstraints:
    """Bounds on the oversampled virtual output.

    r_max: yaw-rate bound [rad/s] (the smaller of the vehicle's max yaw rate and the camera
    rotation-speed limit); r_dot_max: yaw-acceleration bound [rad/s^2]; None: unbounded.
    stride: check every stride-th T_S instant of the horizon (1: all of them, stride times the
    rows per solve; between the checked instants the bound holds to about 3e-3 relative with
    the default 4).
    """

    r_max: float | None = None
    r_dot_max: float | None = None
    stride: int = 4

    def __post_init__(self) -> None:
        for name in ("r_max", "r_dot_max"):
            v = getattr(self, name)
            if v is not None and not (np.isfinite(v) and v > 0.0):
                raise HeadingControlError(f"{name} must be positive or None, got {v}")
        if int(self.stride) != self.stride or self.stride < 1:
            raise HeadingControlError(f"stride must be a positive integer, got {self.stride}")

    @property
    def active(self) -> bool:
        return self.r_max is not None or self.r_dot_max is not None


@dataclass(frozen=True)
class MPCProblemShape:
    """What a variant means in steps: the prediction model, its horizons and substeps."""

    model: DiscreteModel          # prediction model ((8), (4) or (7))
    fast: DiscreteModel           # oversampled model (7) at T_S
    hp: int                       # prediction horizon [steps of model.dt]
    hu: int                       # control horizon [steps of model.dt]
    substeps: int                 # T_S samples per MPC step (N, or 1 at full rate)
    hold: str                     # how u_S is made from u_MPC: 'foh' or 'zoh'
    q: np.ndarray                 # diagonal of Q (3,)
    mu_u: float                   # R


def problem_shape(settings: MPCSettings) -> MPCProblemShape:
    """Translate settings into the prediction model and horizons of its variant."""
    cont = heading_model(settings.model)
    fast = zoh_discretise(cont, settings.t_s)
    q = np.array([settings.mu_psi, settings.mu_r, settings.mu_rdot], dtype=float)
    if settings.variant == "foh":
        return MPCProblemShape(undersampled_foh(cont, settings.t_s, settings.n), fast,
                               settings.hp, settings.hu, settings.n, "foh", q, settings.mu_u)
    if settings.variant == "zoh":
        return MPCProblemShape(undersampled_zoh(cont, settings.t_s, settings.n), fast,
                               settings.hp, settings.hu, settings.n, "zoh", q, settings.mu_u)
    n = settings.n
    return MPCProblemShape(fast, fast, settings.hp * n, settings.hu * n, 1, "zoh", q,
                           settings.mu_u * n * n)


@dataclass(frozen=True)
class Prediction:
    """Stacked predictions Z = Sx x + Su u_prev + Theta dU, Z = (z[k+1], ..., z[k+hp]) flat.

    x is the oversampled model's state ((psi, r), or (psi, r, r_dot) for the third-order model)
    at the MPC instant, u_prev = u_MPC[k-1].
    """

    Sx: np.ndarray      # (3 hp, nx)
    Su: np.ndarray      # (3 hp, 1)
    Theta: np.ndarray   # (3 hp, hu)


def prediction_matrices(model: DiscreteModel, hp: int, hu: int, nx_fast: int | None = None) -> Prediction:
    """Prediction matrices of the outputs z[k+i|k], i = 1..hp, in (x, u_prev, dU).

    Built from the Markov parameters h[m] = C F^m G and the free responses C F^i; for the FOH
    model (8) the last state component is u_prev itself. nx_fast: the virtual model's state
    dimension (None: model.nx - 1 for the FOH-augmented model, model.nx otherwise).
    """
    if nx_fast is None:
        nx_fast = model.nx - 1 if model.hold == "foh" else model.nx
    p = model.C.shape[0]
    nxm = model.nx
    powers = [np.eye(nxm)]
    for _ in range(hp):
        powers.append(model.F @ powers[-1])
    markov = [model.C @ powers[m] @ model.G for m in range(hp)]   # (p, 1)
    Phi = np.vstack([model.C @ powers[i] for i in range(1, hp + 1)])   # (p hp, nxm)
    Gamma = np.zeros((p * hp, hp + 1))   # maps U = (u[k], ..., u[k+hp]) to Z
    for i in range(1, hp + 1):
        rows = slice(p * (i - 1), p * i)
        for j in range(i):
            Gamma[rows, j] = markov[i - 1 - j][:, 0]
        Gamma[rows, i] += model.D[:, 0]
    # U = 1 u_prev + L dU, with u[k+j] = u_prev + sum_{m <= min(j, hu-1)} du[m]
    L = np.zeros((hp + 1, hu))
    for j in range(hp + 1):
        L[j, : min(j, hu - 1) + 1] = 1.0
    Sx = Phi[:, :nx_fast]
    Su = Gamma.sum(axis=1, keepdims=True)
    if nxm > nx_fast:   # FOH-augmented state (x, u_prev)
        Su = Su + Phi[:, nx_fast:]
    return Prediction(Sx, Su, Gamma @ L)


def oversampled_chain(fast: DiscreteModel, hold: str, n: int, x0: np.ndarray, u_prev: np.ndarray,
                      U: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The reference chain of Fig. 7 on many columns at once.

    x0: (nx, c) oversampled states at the first MPC instant; u_prev: (c,) u_MPC[k-1];
    U: (J, c) u_MPC[k..k+J-1]. Each u_MPC is held ('zoh') or interpolated by (6) ('foh') over
    n T_S samples; the oversampled model (7) is simulated. Returns z_S (J n, 3, c) at the T_S
    instants kN .. (k+J)N - 1 and u_S (J n, c).
    """
    U = np.atleast_2d(U)
    J, c = U.shape
    x = np.array(x0, dtype=float).reshape(fast.nx, c)
    u_last = np.asarray(u_prev, dtype=float).reshape(c)
    zs = np.empty((J * n, fast.C.shape[0], c))
    us = np.empty((J * n, c))
    w = np.arange(n) / n
    for j in range(J):
        for i in range(n):
            u = (1.0 - w[i]) * u_last + w[i] * U[j] if hold == "foh" else U[j]
            l = j * n + i
            us[l] = u
            zs[l] = fast.C @ x + fast.D @ u[None, :]
            x = fast.F @ x + fast.G @ u[None, :]
        u_last = U[j]
    return zs, us


@dataclass(frozen=True)
class OversampledPrediction:
    """z_S[kN + l], l = 0..hp N - 1, as Ox x + Ou u_prev + Od dU: arrays (hp N, 3, .)."""

    Ox: np.ndarray
    Ou: np.ndarray
    Od: np.ndarray


def oversampled_matrices(shape: MPCProblemShape) -> OversampledPrediction:
    """Linear map from (x, u_prev, dU) to the oversampled output over the horizon, by superposition."""
    hp, hu, n = shape.hp, shape.hu, shape.substeps
    nx = shape.fast.nx
    ncol = nx + 1 + hu
    x0 = np.zeros((nx, ncol))
    x0[:, :nx] = np.eye(nx)
    u_prev = np.zeros(ncol)
    u_prev[nx] = 1.0
    L = np.zeros((hp, hu))
    for j in range(hp):
        L[j, : min(j, hu - 1) + 1] = 1.0
    U = np.zeros((hp, ncol))
    U += u_prev[None, :]
    U[:, nx + 1:] += L
    zs, _ = oversampled_chain(shape.fast, shape.hold, n, x0, u_prev, U)
    return OversampledPrediction(zs[:, :, :nx], zs[:, :, nx:nx + 1], zs[:, :, nx + 1:])


@dataclass(frozen=True)
class MPCGain:
    """Unconstrained MPC law dU = Kx x + Ku u_prev + Kr Zref_flat (all rows of dU)."""

    Kx: np.ndarray   # (hu, nx)
    Ku: np.ndarray   # (hu, 1)
    Kr: np.ndarray   # (hu, 3 hp)


def qp_matrices(pred: Prediction, q: np.ndarray, mu_u: float) -> tuple[np.ndarray, np.ndarray]:
    """Hessian H = Theta' Qbar Theta + R I and the weighted Theta' Qbar of (5)."""
    hp = pred.Theta.shape[0] // 3
    qbar = np.tile(q, hp)
    ThQ = pred.Theta.T * qbar[None, :]
    H = ThQ @ pred.Theta + mu_u * np.eye(pred.Theta.shape[1])
    return H, ThQ


def unconstrained_gain(pred: Prediction, q: np.ndarray, mu_u: float) -> MPCGain:
    """Minimiser of (5) without bounds: dU = -H^{-1} Theta' Qbar (Sx x + Su u_prev - Zref)."""
    H, ThQ = qp_matrices(pred, q, mu_u)
    M = np.linalg.solve(H, ThQ)
    return MPCGain(-M @ pred.Sx, -M @ pred.Su, M)


class HeadingMPC:
    """The heading MPC of one variant; ``solve`` returns u_MPC[k] and the increments dU.

    Without constraints the precomputed gain is used. With constraints, a DAQP problem (the
    dual active-set solver; exact, where OSQP, used before, stopped at its 1e-4 tolerance) is
    set up once in the constructor; at each solve the unconstrained minimiser is checked against
    the bounds first (a convex QP whose unconstrained minimiser is feasible has it as solution,
    so this is exact and skips the solver most of the time), otherwise DAQP is updated (f, lower,
    upper) and solved from the last working set. Rows of the oversampled bounds that no
    increment can act on (the first T_S samples, set by the past) are left out. If DAQP finds
    the QP infeasible (the state already beyond reach of the bounds) or fails otherwise, the
    unconstrained law is used and ``qp_failures`` counts it; ``force_qp`` always calls the
    solver (tests). bench/bench_qp.py compares DAQP with OSQP on the QPs of a flight.
    """

    def __init__(self, settings: MPCSettings, constraints: HeadingConstraints | None = None,
                 force_qp: bool = False) -> None:
        self.settings = settings
        self.constraints = constraints or HeadingConstraints()
        self.shape = problem_shape(settings)
        self.pred = prediction_matrices(self.shape.model, self.shape.hp, self.shape.hu)
        self.gain = unconstrained_gain(self.pred, self.shape.q, self.shape.mu_u)
        # the first increment of the unconstrained law: du[k] = gain_row @ [x; u_prev; z_ref.ravel()]
        self.gain_row = np.hstack([self.gain.Kx[0], self.gain.Ku[0], self.gain.Kr[0]])
        self.use_qp = self.constraints.active or force_qp
        self.qp_failures = 0
        self.force_qp = force_qp
        self.qp_solves = 0
        self._solver = None
        if self.use_qp:
            self._setup_qp()

    @property
    def period(self) -> float:
        """Sampling period of the MPC [s]: T_MPC, or T_S at full rate."""
        return self.shape.model.dt

    def preview_times(self, t: float) -> np.ndarray:
        """Instants t + i period, i = 1..hp, of the references the MPC needs at time t [s]."""
        return t + self.period * np.arange(1, self.shape.hp + 1)

    def _setup_qp(self) -> None:
        H, ThQ = qp_matrices(self.pred, self.shape.q, self.shape.mu_u)
        self._ThQ = ThQ
        c = self.constraints
        over = oversampled_matrices(self.shape)
        idx = np.arange(1, over.Od.shape[0], c.stride)   # l = 0 does not depend on dU
        rows_d, rows_x, rows_u, bounds = [], [], [], []
        for comp, bound in ((1, c.r_max), (2, c.r_dot_max)):
            if bound is None:
                continue
            rows_d.append(over.Od[idx, comp, :])
            rows_x.append(over.Ox[idx, comp, :])
            rows_u.append(over.Ou[idx, comp, :])
            bounds.append(np.full(len(idx), bound))
        if not rows_d:   # force_qp without bounds: a trivial box far away keeps the QP's shape valid
            rows_d = [np.eye(self.shape.hu)]
            rows_x = [np.zeros((self.shape.hu, self.shape.fast.nx))]
            rows_u = [np.zeros((self.shape.hu, 1))]
            bounds = [np.full(self.shape.hu, 1e20)]
        keep = np.abs(np.vstack(rows_d)).max(axis=1) > 1e-9   # rows free of dU cannot be acted on
        self._Ad = np.vstack(rows_d)[keep]
        self._Ax = np.vstack(rows_x)[keep]
        self._Au = np.vstack(rows_u)[keep]
        self._bound = np.concatenate(bounds)[keep]
        self._solver = DaqpWorkspace()
        self._solver.setup(H, np.zeros(H.shape[0]), self._Ad, self._bound, -self._bound)

    def solve(self, x: np.ndarray, u_prev: float, z_ref: np.ndarray) -> tuple[float, np.ndarray]:
        """u_MPC[k] and dU from the oversampled state x ((psi, r) or (psi, r, r_dot)), u_MPC[k-1],
        z_ref (hp, 3)."""
        z_ref = np.asarray(z_ref, dtype=float)
        if z_ref.shape != (self.shape.hp, 3):
            raise HeadingControlError(f"z_ref must have shape (hp={self.shape.hp}, 3), got {z_ref.shape}")
        x = np.asarray(x, dtype=float)
        if x.shape != (self.shape.fast.nx,):
            raise HeadingControlError(f"x must be the virtual model's state of shape ({self.shape.fast.nx},), got {x.shape}")
        if not self.use_qp:
            du0 = float(self.gain_row @ np.concatenate([x, [u_prev], z_ref.ravel()]))
            return u_prev + du0, np.array([du0])
        du = self.gain.Kx @ x + self.gain.Ku[:, 0] * u_prev + self.gain.Kr @ z_ref.ravel()
        offset = self._Ax @ x + self._Au[:, 0] * u_prev
        if not self.force_qp and np.all(np.abs(self._Ad @ du + offset) <= self._bound):
            # a convex QP whose unconstrained minimiser is feasible has it as its solution
            return u_prev + float(du[0]), du
        free = self.pred.Sx @ x + self.pred.Su[:, 0] * u_prev - z_ref.ravel()
        self._solver.update(f=self._ThQ @ free, lower=-self._bound - offset, upper=self._bound - offset)
        res = self._solver.solve()
        self.qp_solves += 1
        if res.solved:
            du = res.x
        else:                                    # infeasible or failed: the unconstrained law, counted
            self.qp_failures += 1
        return u_prev + float(du[0]), du

    def solve_gain(self, x: np.ndarray, u_prev: float, z_ref: np.ndarray) -> np.ndarray:
        """All increments dU of the unconstrained law (for tests and analysis)."""
        z_ref = np.asarray(z_ref, dtype=float)
        return self.gain.Kx @ x + self.gain.Ku[:, 0] * u_prev + self.gain.Kr @ z_ref.ravel()
