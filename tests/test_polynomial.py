"""PiecewisePolynomial: derivative continuity, exact maxima, jerk cost, JSON round trip."""
import json

import numpy as np
import pytest

from longtake.planning.polynomial import PiecewisePolynomial, poly_max_on_interval, quintic_hermite


def _random_c2(rng, n=4):
    """A C2 chain of quintic Hermite segments through random knot states."""
    states = rng.normal(size=(n + 1, 3, 3)) * [[5.0], [2.0], [1.0]]
    T = rng.uniform(0.5, 3.0, size=n)
    coef = np.stack([quintic_hermite(*states[i], *states[i + 1], T[i]) for i in range(n)])
    return PiecewisePolynomial(T, coef), states


def test_quintic_hermite_meets_its_end_states_and_chain_is_c2():
    rng = np.random.default_rng(1)
    pp, states = _random_c2(rng)
    for i in range(pp.n_segments):
        for d in range(3):
            start = pp.evaluate(pp.knots[i] + 0.0, d) if i == 0 else None
            if start is not None:
                np.testing.assert_allclose(start, states[i, d], rtol=1e-9, atol=1e-9)
            end = pp.segment_end_state(i, d)
            np.testing.assert_allclose(end, states[i + 1, d], rtol=1e-9, atol=1e-9)
            if i + 1 < pp.n_segments:
                nxt = pp.evaluate(pp.knots[i + 1], d)  # start of segment i+1
                np.testing.assert_allclose(end, nxt, rtol=1e-9, atol=1e-9 * (1 + np.abs(end).max()))


def test_derivative_matches_finite_difference():
    rng = np.random.default_rng(2)
    pp, _ = _random_c2(rng)
    t = np.linspace(0.1, pp.duration - 0.1, 17)
    h = 1e-5
    for d in range(3):
        fd = (pp.evaluate(t + h, d) - pp.evaluate(t - h, d)) / (2 * h)
        np.testing.assert_allclose(pp.evaluate(t, d + 1), fd, rtol=1e-5, atol=1e-5)


@pytest.mark.parametrize("which", ["speed", "acc", "jerk"])
def test_exact_maxima_bound_and_attain_dense_sampling(which):
    rng = np.random.default_rng(3)
    pp, _ = _random_c2(rng, 6)
    wind = np.array([1.0, -0.5, 0.2])
    m = {"speed": pp.speed_maxima, "acc": lambda: pp.acceleration_maxima(0.3, wind), "jerk": pp.jerk_maxima}[which]()
    for i in range(pp.n_segments):
        tau = np.linspace(0.0, pp.durations[i], 20001)
        t = pp.knots[i] + tau
        if which == "speed":
            vals = np.linalg.norm(pp.evaluate(t, 1), axis=-1)
        elif which == "acc":
            vals = np.linalg.norm(pp.evaluate(t, 2) + 0.3 * (pp.evaluate(t, 1) - wind), axis=-1)
        else:
            # jerk is discontinuous at knots: evaluate strictly inside the segment
            c3 = np.stack([np.polynomial.polynomial.polyder(pp.coefficients[i, a], 3) for a in range(3)])
            vals = np.linalg.norm(np.stack([np.polynomial.polynomial.polyval(tau, c) for c in c3], -1), axis=-1)
        # exact max is >= every sample and within the sampling error of the best one
        assert m.values[i] >= vals.max() - 1e-9 * (1 + vals.max())
        assert m.values[i] <= vals.max() * (1 + 1e-6) + 1e-9


def test_poly_max_on_interval_known_answer():
    # p(t) = -(t - 1)^2 + 3 on [0, 4]: max 3 at t = 1
    v, tau = poly_max_on_interval(np.array([2.0, 2.0, -1.0]), 4.0)
    assert v == pytest.approx(3.0, abs=1e-12) and tau == pytest.approx(1.0, abs=1e-12)


def test_jerk_cost_matches_quadrature():
    rng = np.random.default_rng(4)
    pp, _ = _random_c2(rng, 3)
    total = 0.0
    for i in range(pp.n_segments):
        x, w = np.polynomial.legendre.leggauss(8)  # exact for degree <= 15 (jerk^2 is degree 4)
        tau = 0.5 * pp.durations[i] * (x + 1)
        c3 = np.stack([np.polynomial.polynomial.polyder(pp.coefficients[i, a], 3) for a in range(3)])
        j = np.stack([np.polynomial.polynomial.polyval(tau, c) for c in c3], -1)
        total += 0.5 * pp.durations[i] * np.sum(w * np.sum(j**2, axis=1))
    assert pp.jerk_cost() == pytest.approx(total, rel=1e-12)


def test_json_round_trip_is_exact():
    rng = np.random.default_rng(5)
    pp, _ = _random_c2(rng)
    doc = json.loads(json.dumps(pp.to_json()))
    back = PiecewisePolynomial.from_json(doc)
    np.testing.assert_array_equal(back.durations, pp.durations)
    np.testing.assert_array_equal(back.coefficients, pp.coefficients)
    t = np.linspace(0, pp.duration, 50)
    np.testing.assert_array_equal(back(t, 2), pp(t, 2))
