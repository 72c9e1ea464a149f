"""The camera reference an online flight publishes (Sec. III-C, with the references of Sec. II).

Each window the online planner publishes (``longtake.online.planner``) brings the camera references of
the kept pieces followed by its unkept legs (``planning.camera.window_reference``:
Sec. II's rules on that trajectory). Those rules make a smooth leg depend on the legs after it:
it aims at the next leg's start (a tangent's angular acceleration there depends on the next
leg's jerk; where the drone is slow at the knot, the tangent is held at the next leg's first
well-defined direction), and a chain of smooth legs depends on every duration in it. The next
window replaces those legs, so the reference of the leg being flown, and of legs already flown,
changes when it is published: swapped as it is, the heading chain would see its reference
jump at the switch (tens of degrees on long plans flown with a slow planner, where the
first-piece bound holds smooth legs long and the quintic's middle moves with the end
acceleration times T^2), and scoring against references recomputed afterwards on the flown legs
would score the camera against what it was never given (bench/README.md measures both).

:class:`PublishedCamera` publishes instead, from the switch time t_k on, the new window's
references plus a correction Delta_k(t), per axis a quintic in t - t_k that starts at the
difference (angle, rate, angular acceleration) between what was published and the new
references at t_k and ends at zero, with zero rate and acceleration, at t_k + T_k. So nothing
before t_k changes (what the heading chain has tracked and previewed up to now stands), the
published references are C2 at every switch (angle, rate and acceleration continuous), and
from t_k + T_k on they are the new window's exactly. T_k is the shortest duration of at least
:data:`BLEND_MIN_S` over which the camera, references and correction together, turns no faster
than ``camera_rate_max``, or than the new references themselves there, or than at the switch
(the rate sampled at :data:`RATE_SAMPLE_HZ`; failing that up to :data:`BLEND_MAX_S`, the
duration with the lowest peak). The flight is scored against these
published references (``online.online_targets``); ``deviation`` measures how far they are from
Sec. II's rules applied afterwards to the whole flown trajectory.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from longtake.planning.polynomial import poly_derivative, polyval, quintic_hermite_matrix

__all__ = ["BLEND_MIN_S", "BLEND_MAX_S", "RATE_SAMPLE_HZ", "CameraSplice", "PublishedCamera"]

#: the shortest correction [s]: the heading MPC's preview (N_p T_MPC = 10 x 0.1 s)
BLEND_MIN_S = 1.0
#: the longest correction [s]
BLEND_MAX_S = 30.0
#: references closer than this at a switch (angle [rad], rate [rad/s], acceleration [rad/s^2]) are
#: the same: no correction (a window's references of the kept legs, recomputed, differ by rounding)
SAME_TOL = 1e-9
#: the rate the published references' camera rate is sampled at [Hz] (``max_rates``)
RATE_SAMPLE_HZ = 1000.0
_AXES = ("heading", "elevation")


@dataclass(frozen=True)
class CameraSplice:
    """One published window's references from ``t_s`` [s]: ``reference`` (a CameraReference)
    plus, on [t_s, t_s + blend_s], per axis the correction quintic (coefficients (3, 6): angle,
    rate, acceleration in t - t_s, lowest order first). ``delta``: per axis the correction's
    (angle [rad], rate [rad/s], acceleration [rad/s^2]) at t_s."""

    t_s: float
    reference: object
    blend_s: float
    delta: dict
    coeffs: dict = field(repr=False)

    def __post_init__(self) -> None:
        if not (math.isfinite(self.t_s) and self.t_s >= 0 and math.isfinite(self.blend_s) and self.blend_s >= 0):
            raise ValueError(f"a splice needs t_s >= 0 and blend_s >= 0, got {self.t_s}, {self.blend_s}")

    def state(self, axis: str, t: np.ndarray) -> np.ndarray:
        """(3, n) angle, rate and acceleration of ``axis`` at times ``t`` (all >= t_s)."""
        ref = self.reference
        out = np.asarray(ref.heading_state(t) if axis == "heading" else ref.elevation_state(t), dtype=float).T.copy()
        if self.blend_s > 0:
            tau = t - self.t_s
            m = tau < self.blend_s
            if np.any(m):
                out[:, m] += polyval(self.coeffs[axis][:, None, :], tau[m])
        return out


def _correction(delta: tuple[float, float, float], T: float) -> np.ndarray:
    """(3, 6) the quintic from (angle, rate, acc) ``delta`` to rest at zero over ``T`` [s] and its
    two derivatives."""
    c = quintic_hermite_matrix(T) @ np.array([*delta, 0.0, 0.0, 0.0])
    return np.stack([poly_derivative(c, k) for k in (0, 1, 2)])


class PublishedCamera:
    """The camera references published so far (see the module docstring): CameraReference's
    ``heading``, ``elevation``, ``heading_state`` and ``elevation_state`` on the switched
    references.

    Args:
        reference: the first window's references (published at t = 0, before take-off).
        rate_max: the plan's ``camera_rate_max`` [rad/s] (sizes the corrections).
    """

    def __init__(self, reference, rate_max: float) -> None:
        if not (math.isfinite(rate_max) and rate_max > 0):
            raise ValueError(f"rate_max must be > 0, got {rate_max}")
        self.rate_max = float(rate_max)
        zero = {a: (0.0, 0.0, 0.0) for a in _AXES}
        self.splices: list[CameraSplice] = [CameraSplice(0.0, reference, 0.0, zero, {})]

    @property
    def knots(self) -> np.ndarray:
        """The leg boundaries [s] of the newest window's references (every leg's, once the last
        window is published)."""
        return self.reference.knots

    @property
    def n_legs(self) -> int:
        return int(len(self.knots) - 1)

    @property
    def duration(self) -> float:
        return float(self.knots[-1])

    @property
    def reference(self):
        """The newest window's references (what the published ones are from its blend's end on)."""
        return self.splices[-1].reference

    def publish(self, t: float, reference) -> CameraSplice:
        """Switch to ``reference`` at ``t`` [s] (not before the last switch), C2 (module docstring)."""
        t = float(t)
        if t < self.splices[-1].t_s:
            raise ValueError(f"a switch at {t} s comes before the last one at {self.splices[-1].t_s} s")
        tt = np.array([t])
        delta = {}
        for axis in _AXES:
            old = self._state(axis, tt)[:, 0]
            new = np.asarray(reference.heading_state(tt) if axis == "heading" else reference.elevation_state(tt),
                             dtype=float).reshape(3)
            delta[axis] = tuple(float(x) for x in old - new)
        scale = max(abs(x) for d in delta.values() for x in d)
        if scale <= SAME_TOL:
            sp = CameraSplice(t, reference, 0.0, delta, {})
        else:
            T, coeffs = self._correction_duration(t, reference, delta)
            sp = CameraSplice(t, reference, T, delta, coeffs)
        self.splices.append(sp)
        return sp

    def _correction_duration(self, t: float, reference, delta: dict) -> tuple[float, dict]:
        """The correction's duration and coefficients (module docstring): the shortest T >=
        BLEND_MIN_S (steps of 25 %) over which the published rate, sampled at RATE_SAMPLE_HZ,
        stays within max(camera_rate_max, the new references' own rate there, the rate at the
        switch); none up to BLEND_MAX_S: the T with the lowest peak."""
        tau = np.arange(int(BLEND_MAX_S * RATE_SAMPLE_HZ) + 1) / RATE_SAMPLE_HZ
        grid = t + tau
        base = {"heading": np.asarray(reference.heading_state(grid), dtype=float)[:, 1],
                "elevation": np.asarray(reference.elevation_state(grid), dtype=float)[:, 1]}
        at_switch = max(abs(float(base[a][0]) + delta[a][1]) for a in _AXES)  # the published rate at t
        best = None
        T = BLEND_MIN_S
        while True:
            coeffs = {a: _correction(delta[a], T) for a in _AXES}
            n = int(np.searchsorted(tau, T, side="right"))
            peak = max(float(np.max(np.abs(base[a][:n] + polyval(coeffs[a][1], tau[:n])))) for a in _AXES)
            cap = max(self.rate_max, at_switch, max(float(np.max(np.abs(base[a][:n]))) for a in _AXES))
            if best is None or peak < best[0]:
                best = (peak, T, coeffs)
            if peak <= cap * (1.0 + 1e-9):
                return T, coeffs
            if T >= BLEND_MAX_S:
                return best[1], best[2]
            T = min(1.25 * T, BLEND_MAX_S)

    # ------------------------------------------------------------------ evaluation
    def _state(self, axis: str, t) -> np.ndarray:
        t = np.asarray(t, dtype=float)
        flat = t.reshape(-1)
        starts = np.array([s.t_s for s in self.splices])
        # a switch time belongs to the new splice (equal there anyway: C2)
        idx = np.clip(np.searchsorted(starts, flat, side="right") - 1, 0, len(self.splices) - 1)
        out = np.empty((3, flat.size))
        for k in np.unique(idx):
            m = idx == k
            out[:, m] = self.splices[int(k)].state(axis, flat[m])
        return out.reshape((3,) + t.shape)

    def heading_state(self, t) -> np.ndarray:
        """The MPC reference z = (psi, r, r_dot) of Eq. (3): shape (..., 3)."""
        return np.moveaxis(self._state("heading", t), 0, -1)

    def elevation_state(self, t) -> np.ndarray:
        return np.moveaxis(self._state("elevation", t), 0, -1)

    def heading(self, t, derivative: int = 0):
        out = self._state("heading", t)[derivative]
        return out[()] if out.ndim == 0 else out

    def elevation(self, t, derivative: int = 0):
        out = self._state("elevation", t)[derivative]
        return out[()] if out.ndim == 0 else out

    def max_rates(self, rate_hz: float = RATE_SAMPLE_HZ) -> np.ndarray:
        """(N,) per leg (``knots``) the largest camera rate ``max(|psi'|, |theta'|)`` [rad/s],
        sampled at ``rate_hz`` and at the legs' ends (a correction added to a tangent or POI
        reference has no exact maximum here; ``camera.max_rates`` is exact on one window's)."""
        from longtake.planning.camera import camera_rate

        kn = np.asarray(self.knots, dtype=float)
        out = np.zeros(kn.size - 1)
        for i in range(out.size):
            t = np.unique(np.concatenate([np.arange(kn[i], kn[i + 1], 1.0 / rate_hz), [kn[i + 1]]]))
            out[i] = float(np.max(camera_rate(self._state("heading", t)[1], self._state("elevation", t)[1])))
        return out

    # ------------------------------------------------------------------ report
    def report(self) -> list[dict]:
        """Per switch after the first: its time, the correction at the switch (angle [deg], rate
        [deg/s] per axis) and its duration [s]."""
        return [{"t_s": s.t_s, "blend_s": s.blend_s,
                 "heading_deg": math.degrees(s.delta["heading"][0]),
                 "heading_rate_deg_s": math.degrees(s.delta["heading"][1]),
                 "elevation_deg": math.degrees(s.delta["elevation"][0]),
                 "elevation_rate_deg_s": math.degrees(s.delta["elevation"][1])} for s in self.splices[1:]]

    def deviation(self, reference, t: np.ndarray) -> dict:
        """RMS and max of the published references minus ``reference`` (Sec. II's rules on the
        flown trajectory) on the times ``t`` [deg], per axis."""
        out = {}
        for axis in _AXES:
            d = np.degrees(self._state(axis, t)[0] - np.asarray(getattr(reference, axis)(t), dtype=float))
            out[axis] = {"rms_deg": float(np.sqrt(np.mean(d**2))), "max_deg": float(np.max(np.abs(d)))}
        return out
