"""Heading MPC (5), the reference chain of Fig. 7, baselines and the elevation filter."""
import json

import numpy as np
import pytest

from longtake.control.baselines import PDHeadingTracker
from longtake.control.elevation import ElevationFilterParams, zero_phase_lowpass
from longtake.control.heading import HeadingController, make_heading_controller, run_chain
from longtake.control.mpc import (
    HeadingConstraints,
    HeadingMPC,
    MPCSettings,
    oversampled_chain,
    oversampled_matrices,
    prediction_matrices,
    problem_shape,
    qp_matrices,
)
from longtake.control.tuning import load_tuned_settings
from longtake.control.virtual_model import HeadingControlError, VirtualModelParams

T_S = 0.005
MODELS = {2: VirtualModelParams(), 3: VirtualModelParams.third_order()}


def ramp(slope):
    return lambda t: np.stack([slope * t, slope * np.ones_like(t), 0.0 * t], axis=1)


def step_ref(t):
    return np.stack([np.where(t >= 0.0, 1.0, 0.0), 0 * t, 0 * t], axis=1)


@pytest.mark.parametrize("order", [2, 3])
@pytest.mark.parametrize("variant", ["foh", "zoh"])
def test_prediction_matrices_match_model_simulation(variant, order):
    s = MPCSettings(hp=8, hu=3, variant=variant, model=MODELS[order])
    shape = problem_shape(s)
    pred = prediction_matrices(shape.model, shape.hp, shape.hu)
    assert pred.Sx.shape == (3 * 8, order)
    rng = np.random.default_rng(3)
    x, u_prev, dU = rng.normal(size=order), rng.normal(), rng.normal(size=3)
    u = u_prev + np.cumsum(np.concatenate([dU, np.zeros(shape.hp - 3 + 1)]))   # u[k..k+hp]
    xm = np.concatenate([x, [u_prev]]) if variant == "foh" else x.copy()
    Z = []
    for i in range(shape.hp):
        xm = shape.model.F @ xm + shape.model.G[:, 0] * u[i]
        Z.append(shape.model.C @ xm + shape.model.D[:, 0] * u[i + 1])
    np.testing.assert_allclose(pred.Sx @ x + pred.Su[:, 0] * u_prev + pred.Theta @ dU, np.concatenate(Z), atol=1e-10)
    # the oversampled map agrees with the chain (6)-(7) and, at MPC instants, with the prediction
    over = oversampled_matrices(shape)
    zs, _ = oversampled_chain(shape.fast, shape.hold, shape.substeps, x[:, None], np.array([u_prev]), u[:shape.hp, None])
    lin = over.Ox @ x + over.Ou[:, :, 0] * u_prev + over.Od @ dU
    np.testing.assert_allclose(lin, zs[:, :, 0], atol=1e-10)
    if variant == "foh":   # z_S[(k+i)N] = z_MPC[k+i]
        np.testing.assert_allclose(lin[s.n::s.n].ravel(), np.concatenate(Z)[:-3], atol=1e-10)


@pytest.mark.parametrize("order", [2, 3])
@pytest.mark.parametrize("variant", ["foh", "zoh", "full_rate"])
def test_gain_equals_the_qp_solution_when_no_bound_active(variant, order):
    s = MPCSettings(hp=6, hu=2, variant=variant, model=MODELS[order])
    gain = HeadingMPC(s)
    qp = HeadingMPC(s, HeadingConstraints(r_max=100.0, r_dot_max=1e4, stride=4))
    rng = np.random.default_rng(7)
    for _ in range(3):
        x, u_prev = rng.normal(size=order) * 0.2, rng.normal() * 0.2
        z_ref = rng.normal(size=(qp.shape.hp, 3)) * 0.2
        u_g, _ = gain.solve(x, u_prev, z_ref)
        u_q, dU = qp.solve(x, u_prev, z_ref)
        np.testing.assert_allclose(dU, qp.solve_gain(x, u_prev, z_ref), atol=1e-9)  # DAQP is exact
        assert u_q == pytest.approx(u_g, abs=1e-9)
    assert qp.qp_failures == 0


def test_constraints_hold_when_active():
    s = MPCSettings(hp=10, hu=3, mu_psi=1.0, mu_r=0.0, mu_rdot=0.0, mu_u=1e-3)
    c = HeadingConstraints(r_max=0.4, r_dot_max=1.5, stride=1)
    t = np.arange(0.0, 6.0, T_S)
    out = run_chain(HeadingController(s, c), t, step_ref)
    free = run_chain(HeadingController(s), t, step_ref)
    # unconstrained, the step exceeds the bounds; constrained, they hold at every T_S to DAQP's tolerance
    assert np.max(np.abs(free["r"])) > 0.4 and np.max(np.abs(free["r_dot"])) > 1.5
    # every T_S instant is checked (stride 1); DAQP (primal tolerance 1e-9) holds them to 1e-8 relative
    assert np.max(np.abs(out["r"])) <= 0.4 * (1 + 1e-8)
    assert np.max(np.abs(out["r_dot"])) <= 1.5 * (1 + 1e-8)
    assert np.max(np.abs(out["r"])) > 0.4 * 0.99   # the rate bound binds
    assert abs(out["psi"][-1] - 1.0) < 1e-2


def test_constrained_solve_is_the_exact_qp_solution():
    """With bounds active, HeadingMPC's dU (DAQP) is the minimiser of (5) under the oversampled
    bounds, as quadprog (an outside Goldfarb-Idnani) finds it, to 1e-8 rad; the bounds bind."""
    import quadprog

    s = MPCSettings(hp=10, hu=3, mu_psi=1.0, mu_r=0.0, mu_rdot=0.0, mu_u=1e-3)
    mpc = HeadingMPC(s, HeadingConstraints(r_max=0.4, r_dot_max=1.5, stride=2))
    H, ThQ = qp_matrices(mpc.pred, mpc.shape.q, mpc.shape.mu_u)
    rng = np.random.default_rng(5)
    checked = 0
    for _ in range(6):
        x = np.zeros(mpc.shape.fast.nx)  # at rest (dU = 0 is feasible), at a random heading
        x[0] = u_prev = rng.uniform(-1.0, 1.0)
        z_ref = np.column_stack([np.full(s.hp, x[0] + rng.uniform(0.5, 2.0)), np.zeros((s.hp, 2))])
        _, dU = mpc.solve(x, u_prev, z_ref)
        free = mpc.pred.Sx @ x + mpc.pred.Su[:, 0] * u_prev - z_ref.ravel()
        offset = mpc._Ax @ x + mpc._Au[:, 0] * u_prev
        G = np.vstack([mpc._Ad, -mpc._Ad])
        h = np.concatenate([mpc._bound - offset, mpc._bound + offset])
        ref = quadprog.solve_qp(H, -(ThQ @ free), -G.T, -h, 0)[0]
        assert np.max(G @ ref - h) > -1e-9  # a bound binds: the unconstrained law would not do
        np.testing.assert_allclose(dU, ref, rtol=0, atol=1e-8)
        checked += 1
    assert checked == 6 and mpc.qp_solves == 6 and mpc.qp_failures == 0


# weights of a PSO run (`run_tune` on order 3, H_p = 10, H_u = 5, seed 0), rounded
THIRD_ORDER = MPCSettings(hp=10, hu=5, mu_psi=26.5, mu_r=2.03, mu_rdot=0.0232, mu_u=11.1, model=MODELS[3])


@pytest.mark.parametrize("s", [load_tuned_settings(), THIRD_ORDER], ids=["tuned", "order3"])
def test_ramp_tracked_with_bounded_settling_error(s):
    t = np.arange(0.0, 6.0, T_S)
    out = run_chain(HeadingController(s), t, ramp(0.5))
    e = out["psi"] - 0.5 * t
    assert np.max(np.abs(e)) < 0.1                     # bounded: < 0.2 s worth of the ramp
    assert np.max(np.abs(e[t > 3.0])) < 1e-3          # settled
    assert np.max(np.abs(out["r"][t > 3.0] - 0.5)) < 1e-3


# the second-order model with the weights of its PSO run (control/tuned_heading.json, rounded)
SECOND_ORDER = MPCSettings(hp=10, hu=5, mu_psi=0.175, mu_r=0.0103, mu_rdot=1.03e-4, mu_u=0.325, model=MODELS[2])


def test_foh_control_continuous_zoh_steps():
    s = SECOND_ORDER   # r_dot depends on u (D != 0): the order-2 case; order 3 is tested below
    t = np.arange(0.0, 3.0, T_S)
    ref = lambda tt: np.stack([np.sin(tt), np.cos(tt), -np.sin(tt)], axis=1)
    foh = run_chain(HeadingController(s.with_variant("foh")), t, ref)
    zoh = run_chain(HeadingController(s.with_variant("zoh")), t, ref)
    n = s.n
    du_mpc = np.abs(np.diff(foh["u_mpc"][::n]))                  # |u_MPC[k] - u_MPC[k-1]|
    du_s = np.abs(np.diff(foh["u_ff"]))
    # within period k the FOH moves by |u_MPC[k] - u_MPC[k-1]| / N per step (Eq. (6))
    per_period = np.abs(np.diff(np.concatenate([[0.0], foh["u_mpc"][::n]])))   # u_MPC[-1] = psi0 = 0
    bound = np.repeat(per_period, n)[:len(du_s)] / n
    np.testing.assert_allclose(du_s, bound, atol=1e-12)   # exactly |du_MPC| / N, Eq. (6)
    assert np.max(du_s) == pytest.approx(np.max(per_period) / n, rel=1e-12)
    assert np.max(du_mpc) > 0.0
    # ZOH: u_S is constant inside a period and jumps at the MPC instants
    dz = np.abs(np.diff(zoh["u_ff"]))
    inside = np.ones(len(dz), bool)
    inside[n - 1::n] = False
    assert np.max(dz[inside]) == 0.0
    assert np.max(dz[~inside]) > 10 * np.max(du_s)
    # so the acceleration reference jumps with ZOH (D != 0) and not with FOH
    assert np.max(np.abs(np.diff(zoh["r_dot"]))) > 5 * np.max(np.abs(np.diff(foh["r_dot"])))


def _jerk(s, out):
    """Heading jerk psi''' [rad/s^3] just after each T_S instant, from the chain's outputs.

    order 3: psi''' = r_ddot = A[2] x + B[2] u_S (u continuous under the FOH); order 2:
    psi''' = d/dt (A[1] x + D[2] u) = A[1] (A x + B u) + D[2] du/dt, du/dt the FOH slope of the period.
    """
    from longtake.control.virtual_model import heading_model
    m = heading_model(s.model)
    if s.model.order == 3:
        x = np.stack([out["psi"], out["r"], out["r_dot"]], axis=1)
        return x @ m.A[2] + m.B[2, 0] * out["u_ff"]
    x = np.stack([out["psi"], out["r"]], axis=1)
    xdot = x @ m.A.T + out["u_ff"][:, None] * m.B[:, 0][None, :]
    u_mpc = out["u_mpc"][::s.n]
    slope = np.diff(np.concatenate([[out["psi"][0]], u_mpc])) / s.t_mpc   # (u_MPC[k] - u_MPC[k-1]) / T_MPC
    return xdot @ m.A[1] + m.D[2, 0] * np.repeat(slope, s.n)[: len(x)]


@pytest.mark.parametrize("order", [2, 3])
def test_foh_heading_jerk_continuous_only_with_order_3(order):
    # With FOH, u_S is continuous and du/dt steps every T_MPC: the jerk of psi steps with it for
    # order 2 (it depends on du/dt through D) and is continuous for order 3 (it depends on u, D = 0).
    s = MPCSettings(hp=10, hu=3, mu_psi=1.0, mu_r=0.1, mu_rdot=1e-3, mu_u=0.1, model=MODELS[order])
    t = np.arange(0.0, 4.0, T_S)
    ref = lambda tt: np.stack([np.sin(2 * tt), 2 * np.cos(2 * tt), -4 * np.sin(2 * tt)], axis=1)
    out = run_chain(HeadingController(s), t, ref)
    late = slice(int(round(1.5 / T_S)), None)  # past the start-up transient (from rest)
    dj = np.abs(np.diff(_jerk(s, out)))
    at_mpc = np.zeros(len(dj), bool)
    at_mpc[s.n - 1::s.n] = True                 # the change from sample kN - 1 to kN
    dj, at_mpc = dj[late], at_mpc[late]
    inside = np.max(dj[~at_mpc])
    # measured: order 2, 15.5 at the MPC instants vs 1.4 inside; order 3, 0.40 vs 0.71
    if order == 3:
        assert np.max(dj[at_mpc]) < 1.5 * inside   # no step: changes O(T_S) everywhere
    else:
        assert np.max(dj[at_mpc]) > 5.0 * inside   # a step at the MPC instants
    # the ZOH of the same model steps the jerk (order 3) or the acceleration (order 2)
    # (measured: 112 vs 14 for order 3, 7.3 vs 0.65 for order 2)
    zoh = run_chain(HeadingController(s.with_variant("zoh")), t, ref)
    sig = zoh["r_dot"] if order == 2 else _jerk(s.with_variant("zoh"), zoh)
    d = np.abs(np.diff(sig))[late]
    assert np.max(d[at_mpc]) > 5.0 * np.max(d[~at_mpc])


def test_pd_baseline_lags_predictive():
    s = load_tuned_settings()
    t = np.arange(0.0, 5.0, T_S)
    ref = lambda tt: np.stack([0.5 * np.sin(2 * tt), np.cos(2 * tt), -2 * np.sin(2 * tt)], axis=1)
    pd = run_chain(PDHeadingTracker(s.model, s.t_s), t, ref)
    mpc = run_chain(make_heading_controller("foh", s), t, ref)
    sel = t > 2.0
    e_pd = np.sqrt(np.mean((pd["psi"] - ref(t)[:, 0])[sel] ** 2))
    e_mpc = np.sqrt(np.mean((mpc["psi"] - ref(t)[:, 0])[sel] ** 2))
    assert e_mpc < 0.5 * e_pd


def test_settings_roundtrip_and_errors(tmp_path):
    s = MPCSettings(hp=12, hu=4, mu_psi=2.0)
    assert MPCSettings.from_dict(json.loads(s.to_json())) == s
    s3 = MPCSettings(hp=12, hu=4, model=MODELS[3])
    assert MPCSettings.from_dict(json.loads(s3.to_json())) == s3
    old = json.loads(s.to_json())
    del old["model"]["order"]                   # a settings file written before the order field
    assert MPCSettings.from_dict(old).model.order == 2
    with pytest.raises(HeadingControlError, match="state of shape"):
        HeadingMPC(s3).solve(np.zeros(2), 0.0, np.zeros((12, 3)))
    with pytest.raises(HeadingControlError):
        MPCSettings(variant="foo")
    with pytest.raises(HeadingControlError):
        MPCSettings(hp=3, hu=5)
    with pytest.raises(HeadingControlError):
        HeadingMPC(s).solve(np.zeros(2), 0.0, np.zeros((3, 3)))
    with pytest.raises(HeadingControlError):
        load_tuned_settings(tmp_path / "missing.json")
    c = HeadingController(s)
    c.step(0.0, step_ref)
    with pytest.raises(HeadingControlError):
        c.step(0.5, step_ref)   # skipped steps are an error
    with pytest.raises(HeadingControlError):
        make_heading_controller("bogus", s)


def test_zero_phase_lowpass():
    t = np.arange(0.0, 20.0, 0.01)
    affine = 0.3 - 0.05 * t
    np.testing.assert_allclose(zero_phase_lowpass(t, affine), affine, atol=1e-9)
    slow = np.sin(2 * np.pi * 0.1 * t)    # well below the 0.5 Hz cutoff: passes, no delay
    f = zero_phase_lowpass(t, slow, ElevationFilterParams(0.5, 2))
    mid = slice(500, 1500)
    lags = np.arange(-20, 21)
    xc = [np.dot(f[mid], np.roll(slow, k)[mid]) for k in lags]
    assert lags[int(np.argmax(xc))] == 0
    fast = np.sin(2 * np.pi * 5.0 * t)    # ten times the cutoff: removed
    assert np.max(np.abs(zero_phase_lowpass(t, fast)[mid])) < 1e-3


def test_make_figures_writes_pngs(tmp_path):
    from longtake.reports.tune_figures import make_figures
    paths = make_figures(tmp_path)
    assert [p.name for p in paths] == ["fig8_foh_oversampling.png", "fig9_ramp_response.png"]
    for p in paths:
        assert p.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and p.stat().st_size > 10_000


def test_camera_ref_fn_duck_types_camera_reference():
    from longtake.control.heading import camera_ref_fn

    class Ref:
        def heading(self, t, derivative=0):
            return [np.sin(t), np.cos(t), -np.sin(t)][derivative]

        def elevation(self, t, derivative=0):
            return np.full_like(t, -0.1) if derivative == 0 else 0.0 * t

    t = np.array([0.0, 0.5, 1.0])
    np.testing.assert_allclose(camera_ref_fn(Ref())(t), np.stack([np.sin(t), np.cos(t), -np.sin(t)], 1))
    np.testing.assert_allclose(camera_ref_fn(Ref(), "elevation")(t)[:, 0], -0.1)


def test_zero_phase_reference_keeps_slow_content_and_derivatives():
    from longtake.control.heading import ZeroPhaseReference

    dt = T_S
    f_slow, f_fast = 0.1, 5.0                     # Hz, against a 0.5 Hz cutoff
    w1, w2 = 2 * np.pi * f_slow, 2 * np.pi * f_fast

    def ref(t):
        psi = np.sin(w1 * t) + 0.01 * np.sin(w2 * t)
        r = w1 * np.cos(w1 * t) + 0.01 * w2 * np.cos(w2 * t)
        return np.stack([psi, r, -w1 * w1 * np.sin(w1 * t) - 0.01 * w2 * w2 * np.sin(w2 * t)], axis=1)
    zp = ZeroPhaseReference(ref, 0.0, 40.0, dt, cutoff_hz=0.5)
    t = np.arange(10.0, 30.0, 0.0123)            # off the table's grid: interpolated
    z = zp(t)
    slow = np.stack([np.sin(w1 * t), w1 * np.cos(w1 * t), -w1 * w1 * np.sin(w1 * t)], axis=1)
    # the 5 Hz ripple (100x the cutoff's attenuation region) is removed, the 0.1 Hz wave kept, no lag
    np.testing.assert_allclose(z[:, 0], slow[:, 0], atol=2e-3)
    np.testing.assert_allclose(z[:, 1], slow[:, 1], atol=1e-2)
    # the filtered r is the derivative of the filtered psi (the filter commutes with d/dt)
    np.testing.assert_allclose(np.gradient(zp.z[:, 0], dt)[2000:6000], zp.z[2000:6000, 1], atol=1e-4)
    np.testing.assert_allclose(zp(np.array([50.0])), ref(np.array([50.0])))   # beyond the table: raw
    affine = ZeroPhaseReference(ramp(0.5), 0.0, 10.0, dt)
    np.testing.assert_allclose(affine(np.array([0.0, 3.3, 10.0])), ramp(0.5)(np.array([0.0, 3.3, 10.0])), atol=1e-9)
