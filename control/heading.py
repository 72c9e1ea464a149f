"""The heading reference chain of Fig. 7 (Sec. IV-D): MPC -> FOH (6) -> oversampled model (7).

Every T_MPC = N T_S the MPC computes u_MPC[k] on the augmented model (8) from the state of the
oversampled virtual model and the previewed camera references z_ref[k+1..k+H_p]; at every T_S
the FOH (6) gives

    u_S[kN + i] = (1 - i/N) u_MPC[k-1] + (i/N) u_MPC[k],   i = 0..N-1,

which drives the oversampled virtual model (7); its output z_S = (psi, r, r_dot) is the
reference of the drone's yaw loop and u_S the feedforward (the NMFC stage, ``control/nmfc.py``,
turns them into a yaw torque). The FOH interpolates between the *previous* and the *current* MPC
output, so the chain lags by nothing but still starts every MPC period from u_MPC[k-1]: this is
the timing (8) accounts for. The 'zoh' variant holds u_MPC[k] over the period; the 'full_rate'
variant runs the MPC at every T_S.

Either virtual model order runs in the chain (``VirtualModelParams.order``: state (psi, r) or
(psi, r, r_dot)). ``ZeroPhaseReference`` low-passes a previewed reference without lag (the
reference is known ahead), for the predictive variants only.

The virtual model runs in open loop from the state given to ``reset`` (the NMFC architecture:
the nominal model is not reset to the measurement, the feedback stage absorbs the difference).
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

import numpy as np

from longtake.control.controllers import CONTROLLERS
from longtake.control.mpc import HeadingConstraints, HeadingMPC, MPCSettings
from longtake.control.virtual_model import HeadingControlError, initial_state

RefFn = Callable[[np.ndarray], np.ndarray]
"""ref_fn(t) -> (len(t), 3) array of (psi, r, r_dot) references [rad, rad/s, rad/s^2] at times t [s]."""


@dataclass(frozen=True)
class HeadingReference:
    """Output of one T_S step of the reference chain.

    psi [rad], r [rad/s], r_dot [rad/s^2]: the oversampled virtual output z_S (the yaw
    reference); u_ff [rad]: u_S, the virtual input (feedforward); u_mpc [rad]: the MPC output
    u_MPC[k] of the current period; mpc_updated: whether the MPC ran at this step.
    """

    psi: float
    r: float
    r_dot: float
    u_ff: float
    u_mpc: float
    mpc_updated: bool


def check_reference(z: np.ndarray, n: int) -> np.ndarray:
    """A reference function's output as (n, 3) rows (psi, r, r_dot), checked finite
    (HeadingControlError otherwise)."""
    z = np.asarray(z, dtype=float)
    if z.ndim == 1 and n == 1 and z.shape[0] == 3:
        z = z[None, :]
    if z.shape != (n, 3):
        raise HeadingControlError(f"ref_fn must return an array of shape ({n}, 3) = (psi, r, r_dot), got {z.shape}")
    if not np.all(np.isfinite(z)):
        raise HeadingControlError("ref_fn returned non-finite references")
    return z


class HeadingController:
    """Predictive heading reference generator (Fig. 7) of variant settings.variant."""

    def __init__(self, settings: MPCSettings, constraints: HeadingConstraints | None = None,
                 force_qp: bool = False) -> None:
        self.settings = settings
        self.mpc = HeadingMPC(settings, constraints, force_qp=force_qp)
        self.fast = self.mpc.shape.fast
        self.substeps = self.mpc.shape.substeps
        self.hold = self.mpc.shape.hold
        self.t_s = settings.t_s
        self.reset()

    def reset(self, psi0: float = 0.0, r0: float = 0.0, t0: float | None = None) -> None:
        """Start the virtual model at heading psi0 [rad], rate r0 [rad/s] (and zero acceleration
        for the third-order model), input u = psi0."""
        self._x = initial_state(self.settings.model, psi0, r0)
        self._u_prev = float(psi0)
        self._u_curr = float(psi0)
        self._l = 0
        self._t0 = t0

    @property
    def state(self) -> np.ndarray:
        """Oversampled virtual state ((psi, r), or (psi, r, r_dot) for order 3) at the next step."""
        return self._x.copy()

    def step(self, t: float, ref_fn: RefFn) -> HeadingReference:
        """Advance one T_S from time t [s]; ref_fn gives the camera references (RefFn)."""
        if self._t0 is None:
            self._t0 = float(t)
        expected = self._t0 + self._l * self.t_s
        if abs(t - expected) > 1e-6 * max(1.0, abs(expected)) + 1e-9:
            raise HeadingControlError(
                f"HeadingController.step called at t={t:.6f} s, expected {expected:.6f} s: call it once per T_S")
        i = self._l % self.substeps
        updated = i == 0
        if updated:
            times = self.mpc.preview_times(expected)
            z_ref = check_reference(ref_fn(times), len(times))
            self._u_prev = self._u_curr
            self._u_curr, _ = self.mpc.solve(self._x, self._u_prev, z_ref)
        if self.hold == "foh":
            w = i / self.substeps
            u = (1.0 - w) * self._u_prev + w * self._u_curr
        else:
            u = self._u_curr
        z = self.fast.C @ self._x + self.fast.D[:, 0] * u
        self._x = self.fast.F @ self._x + self.fast.G[:, 0] * u
        self._l += 1
        return HeadingReference(float(z[0]), float(z[1]), float(z[2]), float(u), self._u_curr, updated)


def camera_ref_fn(camera_reference, angle: str = "heading") -> RefFn:
    """RefFn from any object with ``heading(t, derivative=d)`` / ``elevation(t, derivative=d)``
    (vectorised, radians, d = 0..2), e.g. planning's CameraReference."""
    if angle not in ("heading", "elevation"):
        raise HeadingControlError(f"angle must be 'heading' or 'elevation', got {angle!r}")
    fn = getattr(camera_reference, angle)

    def ref(t: np.ndarray) -> np.ndarray:
        t = np.asarray(t, dtype=float)
        return np.stack([np.asarray(fn(t, derivative=d), dtype=float) * np.ones_like(t) for d in range(3)], axis=1)
    return ref


def make_heading_controller(name: str, settings: MPCSettings | None = None,
                            constraints: HeadingConstraints | None = None):
    """Heading reference generator by name: 'foh' (the paper), 'zoh', 'full_rate', or 'pd'.

    settings default to the tuned ones (control/tuned_heading.json). The 'pd' tracker runs the
    same virtual model (settings.model, of either order) as the predictive variants.
    """
    if settings is None:
        from longtake.control.tuning import load_tuned_settings
        settings = load_tuned_settings()
    if name == "pd":
        from longtake.control.baselines import PDHeadingTracker
        return PDHeadingTracker(settings.model, settings.t_s)
    if name not in CONTROLLERS.values():
        raise HeadingControlError(f"unknown heading controller {name!r}: choose one of "
                                  f"{', '.join(repr(v) for v in CONTROLLERS.values())}")
    return HeadingController(settings.with_variant(name), constraints)


def run_chain(controller, t: np.ndarray, ref_fn: RefFn, psi0: float = 0.0) -> dict[str, np.ndarray]:
    """Run a heading controller over the T_S instants t (uniform); returns arrays of its outputs."""
    controller.reset(psi0, 0.0, float(t[0]))
    out = {k: np.empty(len(t)) for k in ("psi", "r", "r_dot", "u_ff", "u_mpc")}
    for j, tj in enumerate(t):
        res = controller.step(float(tj), ref_fn)
        for k in out:
            out[k][j] = getattr(res, k)
    return out


class ZeroPhaseReference:
    """A RefFn whose (psi, r, r_dot) are zero-phase low-passed (non-causal, for predictive chains).

    The reference is known ahead along the planned trajectory, so, as for the elevation
    (``control/elevation.py``), it can be filtered forwards and backwards without phase lag:
    ref_fn is tabulated every dt [s] on [t0, t_end] and each column filtered by
    ``zero_phase_lowpass`` (Butterworth, cutoff_hz [Hz]); an LTI filter commutes with d/dt, so the
    filtered r and r_dot stay the derivatives of the filtered psi (to the ends' padding).
    Calls at times on the table interpolate linearly; times outside it use ref_fn itself.
    Only a chain that previews the future can use it; the PD tracker (no preview) cannot.
    """

    def __init__(self, ref_fn: RefFn, t0: float, t_end: float, dt: float, cutoff_hz: float = 0.5,
                 order: int = 2) -> None:
        from longtake.control.elevation import ElevationFilterParams, zero_phase_lowpass

        if not (np.isfinite(dt) and dt > 0.0 and t_end > t0 + 2 * dt):
            raise HeadingControlError(f"ZeroPhaseReference needs dt > 0 and t_end > t0 + 2 dt, got {t0}, {t_end}, {dt}")
        self.ref_fn = ref_fn
        self.t = t0 + np.arange(int(np.floor((t_end - t0) / dt + 1e-9)) + 1) * dt
        raw = check_reference(ref_fn(self.t), len(self.t))
        params = ElevationFilterParams(cutoff_hz, order)
        self.z = np.stack([zero_phase_lowpass(self.t, raw[:, j], params) for j in range(3)], axis=1)

    def __call__(self, times: np.ndarray) -> np.ndarray:
        times = np.atleast_1d(np.asarray(times, dtype=float))
        inside = (times >= self.t[0]) & (times <= self.t[-1])
        out = np.empty((len(times), 3))
        if np.any(inside):
            out[inside] = np.stack([np.interp(times[inside], self.t, self.z[:, j]) for j in range(3)], axis=1)
        if not np.all(inside):
            out[~inside] = check_reference(self.ref_fn(times[~inside]), int(np.count_nonzero(~inside)))
        return out
