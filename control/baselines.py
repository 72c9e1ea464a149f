"""Non-predictive heading baseline: a PD / low-pass tracker of the current reference.

The PD tracker drives the same oversampled virtual model (7) with the *current* reference
heading as its set-point, u_S[l] = psi_ref(l T_S): the model's
r_dot = omega_n^2 (psi_ref - psi) - 2 zeta omega_n r is a PD law on the heading error, and the
whole is a second-order low-pass of the reference, without preview. With the third-order
virtual model (``order = 3``) it is the same set-point tracker through that model, a
third-order low-pass (a PD law on the heading error filtered by the extra pole). The runner
gives the tracker the *same* virtual model as the MPC (``make_heading_controller``): the two
then share the smoothing dynamics and differ only by the preview and the optimisation, which is
what the comparison is about. Its output has the same
type as the predictive chain's (``HeadingReference``), so the NMFC stage and the runner use
either. The predictive variants ('zoh', 'full_rate') are selected in ``control/heading.py``.
"""
from __future__ import annotations

import numpy as np

from longtake.control.heading import HeadingReference, RefFn, check_reference
from longtake.control.virtual_model import (
    HeadingControlError,
    VirtualModelParams,
    heading_model,
    initial_state,
    zoh_discretise,
)


class PDHeadingTracker:
    """PD tracker of the current heading reference (no preview); reset()/step() like HeadingController."""

    def __init__(self, params: VirtualModelParams = VirtualModelParams(), t_s: float = 0.005) -> None:
        self.params = params
        self.t_s = float(t_s)
        self.fast = zoh_discretise(heading_model(params), self.t_s)
        self.reset()

    def reset(self, psi0: float = 0.0, r0: float = 0.0, t0: float | None = None) -> None:
        self._x = initial_state(self.params, psi0, r0)
        self._l = 0
        self._t0 = t0

    def step(self, t: float, ref_fn: RefFn) -> HeadingReference:
        if self._t0 is None:
            self._t0 = float(t)
        expected = self._t0 + self._l * self.t_s
        if abs(t - expected) > 1e-6 * max(1.0, abs(expected)) + 1e-9:
            raise HeadingControlError(f"PDHeadingTracker.step called at t={t:.6f} s, expected {expected:.6f} s")
        u = float(check_reference(ref_fn(np.array([expected])), 1)[0, 0])
        z = self.fast.C @ self._x + self.fast.D[:, 0] * u
        self._x = self.fast.F @ self._x + self.fast.G[:, 0] * u
        self._l += 1
        return HeadingReference(float(z[0]), float(z[1]), float(z[2]), u, u, True)
