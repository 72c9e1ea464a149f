"""Virtual heading model (3) and its discretisations (4), (7), (8)."""
import numpy as np
import pytest
import scipy.linalg

from longtake.control.virtual_model import (
    HeadingControlError,
    VirtualModelParams,
    foh_interpolate,
    heading_model,
    identify_second_order,
    initial_state,
    simulate_discrete,
    undersampled_foh,
    undersampled_zoh,
    zoh_discretise,
)


ORDERS = [VirtualModelParams(6.0, 0.9), VirtualModelParams(8.0, 0.9, 3)]


@pytest.mark.parametrize("order", [2, 3])
def test_model_output_is_psi_r_rdot(order):
    # z = (psi, r, r_dot): r_dot from C x + D u must equal the state derivative's second row.
    m = heading_model(VirtualModelParams(5.0, 0.7, order))
    rng = np.random.default_rng(1)
    for _ in range(5):
        x, u = rng.normal(size=order), rng.normal()
        xdot = m.A @ x + m.B[:, 0] * u
        z = m.C @ x + m.D[:, 0] * u
        np.testing.assert_allclose(z, [x[0], x[1], xdot[1]], atol=1e-12)
    # order 2: r_dot depends on u (D != 0); order 3: z = x, D = 0, the jerk depends on u
    assert (m.D[2, 0] != 0.0) == (order == 2)
    assert np.all(m.B[:-1] == 0.0) and m.B[-1, 0] > 0.0


def test_third_order_poles_and_unit_dc_gain():
    w, zeta = 8.0, 0.7
    m = heading_model(VirtualModelParams(w, zeta, 3))
    np.testing.assert_allclose(np.poly(m.A), np.polymul([1.0, w], [1.0, 2 * zeta * w, w * w]), rtol=1e-12)
    x_ss = -np.linalg.solve(m.A, m.B[:, 0])          # steady state for u = 1
    np.testing.assert_allclose(x_ss, [1.0, 0.0, 0.0], atol=1e-12)
    assert VirtualModelParams.third_order() == VirtualModelParams(8.0, 1.0, 3)
    np.testing.assert_allclose(initial_state(VirtualModelParams.third_order(), 0.3, 0.1, 0.2), [0.3, 0.1, 0.2])
    np.testing.assert_allclose(initial_state(VirtualModelParams(), 0.3, 0.1, 0.2), [0.3, 0.1])


@pytest.mark.parametrize("params", ORDERS, ids=["order2", "order3"])
def test_zoh_matches_expm_and_undersampled_zoh_is_zoh_at_t_mpc(params):
    m = heading_model(params)
    d = zoh_discretise(m, 0.005)
    np.testing.assert_allclose(d.F, scipy.linalg.expm(m.A * 0.005), atol=1e-14)
    # G = A^{-1}(F - I) B for invertible A
    np.testing.assert_allclose(d.G, np.linalg.solve(m.A, d.F - np.eye(params.order)) @ m.B, atol=1e-13)
    u4 = undersampled_zoh(m, 0.005, 20)
    direct = zoh_discretise(m, 0.1)
    np.testing.assert_allclose(u4.F, direct.F, atol=1e-12)
    np.testing.assert_allclose(u4.G, direct.G, atol=1e-12)


@pytest.mark.parametrize("params", ORDERS, ids=["order2", "order3"])
@pytest.mark.parametrize("n", [1, 5, 20])
def test_foh_augmented_model_matches_fine_simulation(n, params):
    # Eq. (8) against a step-by-step simulation of (6)-(7): identical to rounding (1e-10), either order.
    m = heading_model(params)
    t_s = 0.005
    fast = zoh_discretise(m, t_s)
    aug = undersampled_foh(m, t_s, n)
    nx = params.order
    assert aug.nx == nx + 1 and np.all(aug.D == 0.0)
    rng = np.random.default_rng(n)
    u_mpc = rng.normal(size=25)
    x = np.array([0.4, -0.3, 1.1][:nx])
    u_prev = 0.2
    xt = np.concatenate([x, [u_prev]])
    for k in range(len(u_mpc)):
        uS = foh_interpolate(u_prev, u_mpc[k], n)
        z_fine = fast.C @ x + fast.D[:, 0] * uS[0]
        np.testing.assert_allclose(aug.C @ xt, z_fine, atol=1e-10)   # C_MPC = (C D), Eq. (8)
        for i in range(n):
            x = fast.F @ x + fast.G[:, 0] * uS[i]
        xt = aug.F @ xt + aug.G[:, 0] * u_mpc[k]
        np.testing.assert_allclose(xt[:nx], x, atol=1e-10)
        assert xt[nx] == u_mpc[k]
        u_prev = u_mpc[k]


def test_foh_interpolation_is_eq6():
    u = foh_interpolate(1.0, 3.0, 4)
    np.testing.assert_allclose(u, [1.0, 1.5, 2.0, 2.5])


@pytest.mark.parametrize("order", [2, 3])
def test_identify_recovers_parameters(order):
    true = VirtualModelParams(4.0, 0.8, order)
    t = np.arange(0, 3, 0.005)
    u = np.where(t > 0.1, 1.0, 0.0)
    x, _ = simulate_discrete(zoh_discretise(heading_model(true), 0.005), np.zeros(order), u[:-1])
    est = identify_second_order(t, u, x[:, 0], VirtualModelParams(6.0, 1.0, order))
    assert est.order == order
    assert est.omega_n == pytest.approx(4.0, rel=1e-6)
    assert est.zeta == pytest.approx(0.8, rel=1e-6)


def test_bad_parameters_raise():
    with pytest.raises(HeadingControlError):
        VirtualModelParams(-1.0, 1.0)
    with pytest.raises(HeadingControlError, match="order must be 2 or 3"):
        VirtualModelParams(6.0, 1.0, 4)
    with pytest.raises(HeadingControlError):
        undersampled_foh(heading_model(), 0.005, 0)
    with pytest.raises(HeadingControlError):
        zoh_discretise(heading_model(), 0.0)
