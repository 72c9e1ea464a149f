"""PSO (Sec. V-A): known minima, determinism for a seed, the tuning problem's ingredients."""
import numpy as np
import pytest

from longtake.control.pso import ParallelEvaluator, PSOParams, pso_minimise
from longtake.control.tuning import ResponseProblem, TuningSpec, ideal_ramp, ideal_step, sign_changes
from longtake.tune import tune_one


def sphere(X):
    return np.sum((X - np.array([0.3, -1.2, 2.0])) ** 2, axis=1)


def test_pso_finds_known_minimum():
    res = pso_minimise(sphere, -np.full(3, 5.0), np.full(3, 5.0), PSOParams(20, 80), np.random.default_rng(0))
    np.testing.assert_allclose(res.x_best, [0.3, -1.2, 2.0], atol=1e-3)
    assert np.all(np.diff(res.history) <= 0.0)   # global best never worsens
    assert res.evaluations == 20 * 81


def test_pso_deterministic_and_independent_of_workers():
    a = pso_minimise(sphere, -np.ones(3) * 5, np.ones(3) * 5, PSOParams(12, 15), np.random.default_rng(42))
    with ParallelEvaluator(sphere, workers=2) as ev:
        b = pso_minimise(ev, -np.ones(3) * 5, np.ones(3) * 5, PSOParams(12, 15), np.random.default_rng(42))
    np.testing.assert_array_equal(a.x_best, b.x_best)
    np.testing.assert_array_equal(a.history, b.history)


@pytest.mark.parametrize("order", [2, 3])
def test_tuning_run_deterministic_for_a_seed(order):
    from longtake.control.virtual_model import VirtualModelParams

    spec = TuningSpec(model=VirtualModelParams() if order == 2 else VirtualModelParams.third_order())
    pso = PSOParams(8, 6)
    r1 = tune_one(8, 2, pso, seed=3, spec=spec, workers=2)
    r2 = tune_one(8, 2, pso, seed=3, spec=spec, workers=2)
    r3 = tune_one(8, 2, pso, seed=4, spec=spec, workers=1)
    assert r1.settings == r2.settings and r1.cost == r2.cost
    assert r3.settings != r1.settings
    assert r1.settings.model.order == order and np.isfinite(r1.cost)


def test_third_order_responses_match_the_chain():
    # The tuning's vectorised closed loop (MPC on (8), FOH, model (7)) equals the reference chain.
    from longtake.control.heading import HeadingController, run_chain
    from longtake.control.virtual_model import VirtualModelParams

    spec = TuningSpec(model=VirtualModelParams.third_order(), duration_s=2.0)
    prob = ResponseProblem(10, 3, spec)
    logw = np.array([[0.5, -0.5, -2.0, 0.0]])
    resp = prob.responses(10.0 ** logw)[1]            # the ramp
    s = prob.settings(logw[0])
    out = run_chain(HeadingController(s), prob.t_fast,
                    lambda t: np.stack([spec.ramp_rad_s * t, spec.ramp_rad_s + 0 * t, 0 * t], axis=1))
    np.testing.assert_allclose(resp["psi"][:, 0], out["psi"], atol=1e-10)
    np.testing.assert_allclose(resp["r_dot"][:, 0], out["r_dot"], atol=1e-9)


def test_ideal_responses():
    spec = TuningSpec()
    assert ideal_step(spec, np.array([spec.time_response_s]))[0] == pytest.approx(0.95 * spec.step_rad, rel=1e-9)
    t = np.array([0.0, 1e-4])
    # both start at rest: zero rate and (numerically) zero acceleration, like every FOH response
    for f in (ideal_step, ideal_ramp):
        y = f(spec, t)
        assert y[0] == 0.0 and abs(y[1]) < 1e-9
    tt = np.linspace(0, 6, 601)
    assert np.all(ideal_ramp(spec, tt) <= spec.ramp_rad_s * tt + 1e-15)   # never ahead of the ramp
    assert abs(ideal_ramp(spec, np.array([6.0]))[0] - 6.0 * spec.ramp_rad_s) < 1e-12


def test_sign_changes():
    t = np.linspace(0, 2, 2001)
    x = np.stack([np.sin(2 * np.pi * t), np.sin(np.pi * t) + 1e-4 * np.sin(200 * t)], axis=1)
    np.testing.assert_array_equal(sign_changes(x), [3, 1])


def test_cost_penalises_bad_responses():
    prob = ResponseProblem(10, 3)
    # a sluggish controller (huge R) and an aggressive, overshooting one cost more than a good one
    good = prob.cost(np.array([[0.0, -1.5, -3.5, -0.3]]))[0]
    sluggish = prob.cost(np.array([[0.0, -1.0, -3.0, 3.0]]))[0]
    aggressive = prob.cost(np.array([[3.0, -4.0, -4.0, -4.0]]))[0]
    assert good < sluggish and good < aggressive
    terms = prob.cost_terms(10.0 ** np.array([[3.0, -4.0, -4.0, -4.0]]))
    assert terms["overshoot"][0] > 0.0
