"""PSO-based tuning of the heading MPC, Sec. V-A, and the tuned-settings file.

For given (H_p, H_u) the four weights (mu_psi, mu_r, mu_rdot, mu_u) are searched on a log10
scale. A candidate is scored on the *oversampled* closed-loop responses of the reference chain
(MPC on (8) -> FOH (6) -> model (7)) to a heading step and a heading ramp, both starting at
t = 0 from rest (the MPC previews the references, which start at t = 0, so nothing can be
anticipated before it):

* ideal responses: the step response of omega^3/(s + omega)^3, which has zero initial rate and
  acceleration like every FOH response, with omega = 6.296 / T_resp (95 % at T_resp = 1 s); and
  for the ramp an error e(t) = s (t + omega t^2) e^{-omega t} to the ramp (zero initial rate and
  acceleration, no overshoot, decays within ~T_resp, zero steady lag since the ramp is
  previewed);
* templates: upper = ideal(t + delta) + tol A, lower = ideal(t - delta) - tol A;
* cost = mean-square distance to the ideal (normalised by the amplitude) + penalties for
  leaving the template (mean-square excursion and fraction of samples out), overshoot,
  undershoot (any backward motion), non-minimum-phase start (moving the wrong way) and
  oscillation (sign changes of r_dot beyond the one of the ideal).

The closed loop is simulated at T_MPC, vectorised over the whole swarm, and the oversampled
output reconstructed exactly by running (6)-(7) over each MPC period (columns = periods x
particles); a swarm of 24 costs a few milliseconds.
"""
from __future__ import annotations

import json
from dataclasses import asdict, dataclass, field
from pathlib import Path

import numpy as np

from longtake.control import DEFAULT_TUNED_PATH  # the one definition, re-exported here
from longtake.control.mpc import MPCSettings, oversampled_chain, prediction_matrices, problem_shape
from longtake.control.virtual_model import HeadingControlError, VirtualModelParams

OMEGA_95 = 6.295793621871612
"""omega T at which the step response of omega^3/(s+omega)^3 reaches 95 %."""


@dataclass(frozen=True)
class TuningSpec:
    """The tuning experiment.

    t_s [s], n: rates; model: virtual model; time_response_s: 95 % time of the ideal step [s];
    duration_s: simulated time [s]; step_rad: step amplitude [rad]; ramp_rad_s: ramp slope
    [rad/s]; tol: template half-width as a fraction of the amplitude; shift_s: template time
    shift [s]; w_*: penalty weights; log10_bounds: search box of every log10 weight.
    """

    t_s: float = 0.005
    n: int = 20
    model: VirtualModelParams = field(default_factory=VirtualModelParams)
    time_response_s: float = 1.0
    duration_s: float = 3.0
    step_rad: float = 1.0
    ramp_rad_s: float = 0.5
    tol: float = 0.05
    shift_s: float = 0.15
    w_template: float = 10.0
    w_overshoot: float = 50.0
    w_undershoot: float = 50.0
    w_nmp: float = 50.0
    w_oscillation: float = 0.2
    log10_bounds: tuple[float, float] = (-4.0, 3.0)

    def __post_init__(self) -> None:
        if self.time_response_s <= 0 or self.duration_s <= self.time_response_s:
            raise HeadingControlError("need 0 < time_response_s < duration_s")
        if self.step_rad <= 0 or self.ramp_rad_s <= 0 or self.tol <= 0 or self.shift_s < 0:
            raise HeadingControlError("step_rad, ramp_rad_s and tol must be positive, shift_s >= 0")
        if self.log10_bounds[0] >= self.log10_bounds[1]:
            raise HeadingControlError("log10_bounds must be (low, high) with low < high")

    @property
    def omega(self) -> float:
        return OMEGA_95 / self.time_response_s


def ideal_step(spec: TuningSpec, t: np.ndarray) -> np.ndarray:
    """Ideal step response [rad]: A (1 - e^{-w t}(1 + w t + (w t)^2 / 2)), zero for t < 0."""
    x = spec.omega * np.maximum(t, 0.0)
    return spec.step_rad * (1.0 - np.exp(-x) * (1.0 + x + 0.5 * x * x))


def ideal_ramp(spec: TuningSpec, t: np.ndarray) -> np.ndarray:
    """Ideal ramp response [rad]: s t - s (t + w t^2) e^{-w t}, zero for t < 0."""
    t = np.maximum(t, 0.0)
    s, w = spec.ramp_rad_s, spec.omega
    return s * t - s * (t + w * t * t) * np.exp(-w * t)


class ResponseProblem:
    """Closed-loop step and ramp responses of the FOH chain for many weight vectors at once.

    Picklable; holds the prediction matrices of one (hp, hu), computed once.
    """

    def __init__(self, hp: int, hu: int, spec: TuningSpec = TuningSpec()) -> None:
        self.hp, self.hu, self.spec = int(hp), int(hu), spec
        self.base = MPCSettings(hp=hp, hu=hu, n=spec.n, t_s=spec.t_s, variant="foh", model=spec.model)
        self.shape = problem_shape(self.base)
        self.pred = prediction_matrices(self.shape.model, self.shape.hp, self.shape.hu)
        t_mpc = self.base.t_mpc
        self.k_steps = int(round(spec.duration_s / t_mpc))
        self.t_fast = np.arange(self.k_steps * spec.n) * spec.t_s
        k = np.arange(self.k_steps)[:, None]
        t_prev = (k + np.arange(1, hp + 1)[None, :]) * t_mpc          # (K, hp) preview instants
        z_step = np.zeros((self.k_steps, hp, 3))
        z_step[:, :, 0] = spec.step_rad
        z_ramp = np.zeros((self.k_steps, hp, 3))
        z_ramp[:, :, 0] = spec.ramp_rad_s * t_prev
        z_ramp[:, :, 1] = spec.ramp_rad_s
        self.z_refs = (z_step.reshape(self.k_steps, -1), z_ramp.reshape(self.k_steps, -1))
        self.ideal = (ideal_step(spec, self.t_fast), ideal_ramp(spec, self.t_fast))
        dt = spec.shift_s
        self.upper = (ideal_step(spec, self.t_fast + dt) + spec.tol * spec.step_rad,
                      ideal_ramp(spec, self.t_fast + dt) + spec.tol * spec.ramp_rad_s * spec.time_response_s)
        self.lower = (ideal_step(spec, self.t_fast - dt) - spec.tol * spec.step_rad,
                      ideal_ramp(spec, self.t_fast - dt) - spec.tol * spec.ramp_rad_s * spec.time_response_s)
        self.scales = (spec.step_rad, spec.ramp_rad_s * spec.time_response_s)
        self.targets = (np.full_like(self.t_fast, spec.step_rad), spec.ramp_rad_s * self.t_fast)

    def settings(self, log10_w: np.ndarray) -> MPCSettings:
        w = 10.0 ** np.asarray(log10_w, dtype=float)
        return MPCSettings(hp=self.hp, hu=self.hu, mu_psi=float(w[0]), mu_r=float(w[1]), mu_rdot=float(w[2]),
                           mu_u=float(w[3]), n=self.spec.n, t_s=self.spec.t_s, variant="foh", model=self.spec.model)

    def gains(self, W: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """First rows of the unconstrained gains for weights W (P, 4): Kx (P,nx), Ku (P,), Kr (P,3hp)."""
        Th, Sx, Su = self.pred.Theta, self.pred.Sx, self.pred.Su[:, 0]
        qbar = np.tile(W[:, None, :3], (1, self.hp, 1)).reshape(len(W), -1)            # (P, 3hp)
        ThQ = Th.T[None, :, :] * qbar[:, None, :]                                         # (P, hu, 3hp)
        H = ThQ @ Th[None] + W[:, 3, None, None] * np.eye(self.hu)[None]
        M = np.linalg.solve(H, ThQ)[:, 0, :]                                              # (P, 3hp)
        return -M @ Sx, -M @ Su, M

    def responses(self, W: np.ndarray) -> list[dict[str, np.ndarray]]:
        """Oversampled step and ramp responses for weights W (P, 4) (linear, not log)."""
        Kx, Ku, Kr = self.gains(W)
        F = self.shape.model.F
        G = self.shape.model.G[:, 0]
        P = len(W)
        nx = self.shape.fast.nx
        out = []
        for z_ref in self.z_refs:
            x = np.zeros((P, nx + 1))             # (x, u_prev) of model (8), x = (psi, r[, r_dot])
            U = np.empty((self.k_steps, P))
            X0 = np.empty((self.k_steps, nx, P))
            Up = np.empty((self.k_steps, P))
            for k in range(self.k_steps):
                du = np.einsum("pj,pj->p", Kx, x[:, :nx]) + Ku * x[:, nx] + Kr @ z_ref[k]
                u = x[:, nx] + du
                X0[k], Up[k], U[k] = x[:, :nx].T, x[:, nx], u
                x = x @ F.T + u[:, None] * G[None, :]
            zs, us = oversampled_chain(self.shape.fast, "foh", self.spec.n,
                                       X0.transpose(1, 0, 2).reshape(nx, -1), Up.reshape(-1), U.reshape(1, -1))
            # zs (n, 3, K*P) columns ordered (k, p) -> (K n, 3, P) in time order
            zs = zs.reshape(self.spec.n, 3, self.k_steps, P).transpose(2, 0, 1, 3).reshape(-1, 3, P)
            us = us.reshape(self.spec.n, self.k_steps, P).transpose(1, 0, 2).reshape(-1, P)
            out.append({"psi": zs[:, 0, :], "r": zs[:, 1, :], "r_dot": zs[:, 2, :], "u_s": us,
                        "u_mpc": U})
        return out

    def cost_terms(self, W: np.ndarray) -> dict[str, np.ndarray]:
        """The terms of the tuning cost for weights W (P, 4), each (P,)."""
        terms = {k: np.zeros(len(W)) for k in ("mse", "template", "overshoot", "undershoot", "nmp", "oscillation")}
        for j, resp in enumerate(self.responses(W)):
            y = resp["psi"]
            scale = self.scales[j]
            ideal = self.ideal[j][:, None]
            terms["mse"] += np.mean((y - ideal) ** 2, axis=0) / scale ** 2
            exc = np.maximum(0.0, y - self.upper[j][:, None]) + np.maximum(0.0, self.lower[j][:, None] - y)
            terms["template"] += np.mean(exc ** 2, axis=0) / scale ** 2 + np.mean(exc > 0.0, axis=0)
            terms["overshoot"] += np.maximum(0.0, np.max(y - self.targets[j][:, None], axis=0)) / scale
            terms["nmp"] += np.maximum(0.0, -np.min(y, axis=0)) / scale
            terms["undershoot"] += np.sum(np.maximum(0.0, -np.diff(y, axis=0)), axis=0) / scale
            terms["oscillation"] += np.maximum(0.0, sign_changes(resp["r_dot"]) - 1.0)
        return terms

    def cost(self, log10_W: np.ndarray) -> np.ndarray:
        """Tuning cost of log10 weights (P, 4): the PSO's objective."""
        W = 10.0 ** np.atleast_2d(np.asarray(log10_W, dtype=float))
        with np.errstate(all="ignore"):
            t = self.cost_terms(W)
            s = self.spec
            c = (t["mse"] + s.w_template * t["template"] + s.w_overshoot * t["overshoot"]
                 + s.w_undershoot * t["undershoot"] + s.w_nmp * t["nmp"] + s.w_oscillation * t["oscillation"])
        return np.where(np.isfinite(c), c, np.inf)

    def __call__(self, log10_W: np.ndarray) -> np.ndarray:
        return self.cost(log10_W)


def sign_changes(x: np.ndarray, rel_threshold: float = 0.02) -> np.ndarray:
    """Sign changes of each column of x (T, P), ignoring |x| below rel_threshold max|x| (hysteresis)."""
    th = rel_threshold * np.max(np.abs(x), axis=0, keepdims=True)
    sgn = np.where(x > th, 1, np.where(x < -th, -1, 0))
    counts = np.zeros(x.shape[1])
    for p in range(x.shape[1]):
        s = sgn[:, p]
        s = s[s != 0]
        counts[p] = np.count_nonzero(s[1:] != s[:-1])
    return counts


def tuned_settings_json(settings: MPCSettings, **extra) -> str:
    """The text of a tuned settings file (``load_tuned_settings`` reads it back): the settings and
    any extra, JSON-serialisable information. ``longtake tune`` writes it atomically."""
    return json.dumps({"settings": settings.to_dict(), **extra}, indent=2) + "\n"


def load_tuned_settings(path: Path | str | None = None) -> MPCSettings:
    """The tuned heading MPC settings (default: control/tuned_heading.json, written by `longtake tune`)."""
    path = Path(path) if path is not None else DEFAULT_TUNED_PATH
    if not path.is_file():
        raise HeadingControlError(f"tuned settings file {path} not found: run `longtake tune` to write it")
    try:
        doc = json.loads(path.read_text())
        return MPCSettings.from_dict(doc["settings"])
    except (KeyError, TypeError, ValueError, RecursionError) as exc:  # ValueError: bad JSON, bad UTF-8, bad values
        raise HeadingControlError(f"tuned settings file {path} is malformed ({exc}): rerun `longtake tune`") from exc


def spec_to_dict(spec: TuningSpec) -> dict:
    return asdict(spec)
