"""kinematic_maxima (the limits of (2) on every segment at once) against batch_poly_max, bit for
bit, and against a dense-sampling reference refined by Brent's method (no companion matrix)."""
import numpy as np
import pytest
from scipy.optimize import brentq, minimize_scalar

from longtake.planning.polynomial import poly_derivative
from longtake.planning.polynomial_maxima import (SCREEN_MIN_ROWS, batch_poly_max, kinematic_maxima,
                                                 squared_norm_coeffs)

DRAG = 0.25


def _per_family(c, T, drag, wind=None):
    """(6, S) by batch_poly_max one family at a time (what constraint_ratios computed before)."""
    vc = poly_derivative(c, 1)[:, :, :-1]
    ac = poly_derivative(c, 2)[:, :, :-1] + drag * vc
    if wind is not None and drag != 0.0:
        ac = ac.copy()
        ac[:, :, 0] -= drag * np.asarray(wind, dtype=float)
    jc = poly_derivative(c, 3)[:, :, :-3]
    top, _, inner = batch_poly_max(squared_norm_coeffs(vc), T, interior=True)
    acc = batch_poly_max(squared_norm_coeffs(ac), T)[0]
    vz = vc[:, 2]
    low = batch_poly_max(np.concatenate([squared_norm_coeffs(jc), vz, -vz]), np.tile(T, 3))[0].reshape(3, -1)
    return np.stack([np.sqrt(np.maximum(top, 0.0)), np.sqrt(np.maximum(acc, 0.0)), np.sqrt(np.maximum(low[0], 0.0)),
                     np.maximum(low[1], 0.0), np.maximum(low[2], 0.0), np.sqrt(np.maximum(inner, 0.0))])


def _from_velocity(v):
    """(3, 6) position coefficients whose velocity has the coefficients ``v`` (3, <= 5)."""
    c = np.zeros((3, 6))
    v = np.asarray(v, dtype=float)
    c[:, 1 : 1 + v.shape[1]] = v / np.arange(1, 1 + v.shape[1])
    return c


def _special_segments():
    """Segments built to be hard: near-double critical points of the speed, maxima at an end,
    degree drops (rest, constant velocity, planar, cubic), a vertical-only flight."""
    segs = []
    for eps in (-3e-6, -1e-4, -1e-2, 0.0, 1e-6):
        # v_x = 1 + k s^3 + eps s, s = tau - 0.5 (T = 1): speed critical at s = +-sqrt(-eps / 3k),
        # a local maximum and minimum 2 sqrt(-eps / 3k) apart (a double root at eps = 0)
        k = 2.0
        s3 = np.array([-0.125, 0.75, -1.5, 1.0]) * k  # k (tau - 0.5)^3
        s1 = np.array([-0.5, 1.0, 0.0, 0.0]) * eps
        vx = s3 + s1 + np.array([1.0, 0.0, 0.0, 0.0])
        segs.append((_from_velocity(np.stack([vx, 0.3 * vx, 0.1 * vx])), 1.0))
    segs.append((np.zeros((3, 6)), 2.0))  # at rest
    segs.append((_from_velocity(np.array([[2.0], [-1.0], [0.5]])), 3.0))  # constant velocity
    segs.append((_from_velocity(np.array([[0.0, 1.0], [1.0, 0.5], [0.0, 0.0]])), 1.5))  # planar, speed up to the end
    segs.append((_from_velocity(np.array([[3.0, -1.0], [0.0, 0.0], [0.0, 0.0]])), 2.0))  # slowing down: max at 0
    segs.append((_from_velocity(np.array([[0.0, 0.0, 0.0], [0.0, 0.0, 0.0], [1.0, -2.0, 0.5]])), 2.5))  # vertical
    c = np.zeros((3, 6))
    c[:, :4] = [[0.0, 1.0, 0.5, -0.2], [1.0, 0.0, -0.3, 0.1], [5.0, 0.2, 0.0, 0.0]]  # a cubic (jerk constant)
    segs.append((c, 1.7))
    return segs


def _random_segments(rng, n):
    c = rng.normal(size=(n, 3, 6)) * np.array([5.0, 3.0, 1.0, 0.5, 0.2, 0.05])
    T = rng.uniform(0.3, 6.0, n)
    return c, T


def test_kinematic_maxima_equal_batch_poly_max_bit_for_bit():
    rng = np.random.default_rng(12)
    segs = _special_segments()
    cs = np.stack([s[0] for s in segs])
    Ts = np.array([s[1] for s in segs])
    checked = 0
    for S in (1, 2, 5, 9, 3 * SCREEN_MIN_ROWS // 3 - 1, SCREEN_MIN_ROWS + 3):  # one pass; and the screened path
        c, T = _random_segments(rng, S)
        c = np.concatenate([c, cs])
        T = np.concatenate([T, Ts])
        for drag, wind in ((DRAG, None), (DRAG, np.array([3.0, -1.0, 0.5])), (0.0, None)):
            np.testing.assert_array_equal(kinematic_maxima(c, T, drag, wind), _per_family(c, T, drag, wind))
            checked += 1
    assert checked == 18
    with pytest.raises(ValueError, match="quintic"):
        kinematic_maxima(np.zeros((2, 3, 5)), np.ones(2), DRAG)


def _dense_max(f, T, n=4001):
    """max of f on [0, T]: the best of n samples, refined by bounded Brent around the best few."""
    t = np.linspace(0.0, T, n)
    y = f(t)
    best = float(np.max(y))
    h = T / (n - 1)
    for i in np.argsort(y)[-4:]:
        lo, hi = max(0.0, t[i] - h), min(T, t[i] + h)
        r = minimize_scalar(lambda s: -float(f(np.array([s]))[0]), bounds=(lo, hi), method="bounded",
                            options={"xatol": 1e-13 * max(T, 1.0)})
        best = max(best, -float(r.fun))
    return best


def _interior_critical_speed(v, dv, T, n=20001):
    """max ||v|| at the roots of (||v||^2)' = 2 v . v' strictly inside (0, T) (0 without any):
    sign changes on a dense grid, each root by brentq."""
    t = np.linspace(0.0, T, n)
    g = np.einsum("at,at->t", v(t), dv(t))
    out = 0.0
    if not np.any(np.abs(g) > 1e-12 * np.max(np.abs(g), initial=1.0)):
        return out  # a constant speed: no isolated critical point
    for i in np.flatnonzero(g[1:-1] == 0.0) + 1:  # a root on the grid itself
        out = max(out, float(np.linalg.norm(v(t[i : i + 1])[:, 0])))
    for i in np.flatnonzero(np.sign(g[:-1]) * np.sign(g[1:]) < 0):
        r = brentq(lambda s: float(np.dot(v(np.array([s]))[:, 0], dv(np.array([s]))[:, 0])), t[i], t[i + 1],
                   xtol=1e-15)
        out = max(out, float(np.linalg.norm(v(np.array([r]))[:, 0])))
    return out


def _vec(coeffs):
    """t -> (3, n) values of the vector polynomial ``coeffs`` (3, K), lowest first."""
    return lambda t: np.stack([np.polynomial.polynomial.polyval(t, coeffs[a]) for a in range(3)])


@pytest.mark.parametrize("seed", [0, 1])
def test_kinematic_maxima_equal_a_dense_sampling_reference(seed):
    """Every maximum equals the sampled-and-refined one to 1e-11 of its scale (the samples never
    exceed it), on random quintic segments and on the hard ones: near-double critical points,
    maxima at an end, degree drops. The interior critical speed equals brentq's on the sign
    changes of (||v||^2)'."""
    rng = np.random.default_rng(seed)
    c, T = _random_segments(rng, 25)
    segs = _special_segments()
    c = np.concatenate([c, np.stack([s[0] for s in segs])])
    T = np.concatenate([T, np.array([s[1] for s in segs])])
    wind = np.array([2.0, 1.0, -0.5])
    m = kinematic_maxima(c, T, DRAG, wind, screen=False)  # the one pass (36 rows would be screened)
    np.testing.assert_allclose(kinematic_maxima(c, T, DRAG, wind), m, rtol=1e-13, atol=1e-13)
    at_end = 0
    for s in range(T.size):
        p = _vec(c[s])
        v = _vec(poly_derivative(c[s], 1))
        a = _vec(poly_derivative(c[s], 2))
        j = _vec(poly_derivative(c[s], 3))
        fams = [lambda t: np.linalg.norm(v(t), axis=0),
                lambda t: np.linalg.norm(a(t) + DRAG * (v(t) - wind[:, None]), axis=0),
                lambda t: np.linalg.norm(j(t), axis=0),
                lambda t: v(t)[2], lambda t: -v(t)[2]]
        for k, f in enumerate(fams):
            ref = max(_dense_max(f, T[s]), 0.0)
            scale = max(1.0, ref)
            assert abs(m[k, s] - ref) <= 1e-11 * scale, (s, k, m[k, s], ref)
            ends = max(float(f(np.array([0.0]))[0]), float(f(np.array([T[s]]))[0]), 0.0)
            at_end += ref <= ends + 1e-12 * scale
        assert p(np.array([0.0])).shape == (3, 1)
        if s == 25 + 3:
            # eps = 0: an exact double root of (||v||^2)', a stationary inflection of the speed.
            # Its computed roots are a complex pair ~1e-8 off the axis, counted or not by the
            # 1e-7 tolerance (here not: the speed has no interior extremum, and its maximum,
            # checked above, is at an end); the brentq reference sees a grid zero there
            continue
        ref_in = _interior_critical_speed(v, a, T[s])
        assert abs(m[5, s] - ref_in) <= 1e-9 * max(1.0, ref_in), (s, m[5, s], ref_in)
    assert at_end >= 10  # the cases with a maximum at an end were met, not only interior ones


def test_eigenvalues_without_the_public_wrapper_are_numpys():
    # _eigvals calls the gufunc behind np.linalg.eigvals: the same numbers; a matrix it cannot
    # handle (not finite) goes to np.linalg.eigvals, which raises as before
    from longtake.planning.polynomial_maxima import _eigvals

    rng = np.random.default_rng(5)
    a = rng.normal(size=(7, 5, 5))
    ref = np.linalg.eigvals(a)
    assert np.array_equal(_eigvals(a), ref)
    bad = a.copy()
    bad[2, 1, 1] = np.nan
    with pytest.raises(np.linalg.LinAlgError):
        _eigvals(bad)


def test_eigenvalues_fall_back_to_numpys_function_without_the_private_gufunc(monkeypatch):
    # numpy.linalg._umath_linalg is private: a numpy without its eigvals (or with another
    # signature) makes the module use np.linalg.eigvals, not fail at import; the maxima agree
    import numpy.linalg._umath_linalg as private

    from longtake.planning import polynomial_maxima as pm

    assert pm._private_eigvals() is private.eigvals  # this numpy (constraints.txt): the gufunc
    with monkeypatch.context() as m:  # (np.linalg.eigvals itself needs it back afterwards)
        m.delattr(private, "eigvals")
        assert pm._private_eigvals() is None
    gufunc = private.eigvals

    def other(a, **kw):  # a gufunc that answers otherwise (here: real parts only)
        return gufunc(a, **kw).real

    with monkeypatch.context() as m:
        m.setattr(private, "eigvals", other)
        assert pm._private_eigvals() is None
    rng = np.random.default_rng(6)
    c = rng.normal(size=(40, 3, 6))
    T = rng.uniform(0.5, 3.0, 40)
    ref = pm.kinematic_maxima(c, T, 0.3, screen=False)
    monkeypatch.setattr(pm, "_EIGVALS", None)
    np.testing.assert_allclose(pm.kinematic_maxima(c, T, 0.3, screen=False), ref, rtol=1e-12, atol=1e-12)
    a = rng.normal(size=(4, 5, 5))
    np.testing.assert_array_equal(pm._eigvals(a), np.linalg.eigvals(a))
