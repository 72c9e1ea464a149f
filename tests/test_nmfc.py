"""NMFC yaw stage (Sec. IV-A): smooth reference response, stiff disturbance rejection."""
import numpy as np
import pytest

from longtake.control.heading import HeadingController, run_chain
from longtake.control.mpc import MPCSettings
from longtake.control.nmfc import I_ZZ_BEBOP2, NMFCGains, NMFCYaw
from longtake.control.virtual_model import HeadingControlError, identify_second_order

T_S = 0.005
SUB = 10   # rigid yaw integrated at T_S / 10, torque held over T_S


def fly_yaw(ref, gains, disturbance, psi0=0.0):
    """Rigid yaw I_zz r_dot = tau + d(t) under NMFC; ref: dict of psi, r, r_dot at the T_S instants."""
    nmfc = NMFCYaw(gains, T_S)
    psi, r = psi0, 0.0
    n = len(ref["psi"])
    out = np.empty(n)
    h = T_S / SUB
    for l in range(n):
        out[l] = psi
        tau = nmfc.step(ref["psi"][l], ref["r"][l], ref["r_dot"][l], psi, r)
        for s in range(SUB):
            t = l * T_S + s * h
            acc = (tau + disturbance(t)) / gains.i_zz
            psi += h * r + 0.5 * h * h * acc   # exact for constant acceleration over h
            r += h * acc
    return out


def reference_step(t):
    return np.stack([np.ones_like(t), 0 * t, 0 * t], axis=1)


@pytest.fixture(scope="module", params=[2, 3], ids=["order2", "order3"])
def chain(request):
    from longtake.control.virtual_model import VirtualModelParams

    model = VirtualModelParams() if request.param == 2 else VirtualModelParams.third_order()
    t = np.arange(0.0, 4.0, T_S)
    ref = run_chain(HeadingController(MPCSettings(model=model)), t, reference_step)
    return t, ref


def settle_time(t, e, frac, t_from):
    """Last time after t_from at which |e| exceeds frac * max|e| (minus t_from)."""
    mask = t >= t_from
    peak = np.max(np.abs(e[mask]))
    out = np.nonzero(mask & (np.abs(e) > frac * peak))[0]
    return t[out[-1]] - t_from


def test_disturbance_rejected_faster_than_reference_response(chain):
    t, ref = chain
    gains = NMFCGains()
    d0, t_d = 0.02, 2.0   # 0.02 N m yaw torque step (about 6 rad/s^2 on I_zz) at 2 s
    clean = fly_yaw(ref, gains, lambda tt: 0.0)
    hit = fly_yaw(ref, gains, lambda tt: d0 if tt >= t_d else 0.0)
    # Without disturbance the real yaw follows the nominal model closely (feedforward exact).
    assert np.max(np.abs(clean - ref["psi"])) < 2e-3
    e = hit - clean
    t_dist = settle_time(t, e, 0.05, t_d)
    # reference response: 95 % of the 1 rad step
    t_ref = t[np.nonzero(np.abs(ref["psi"] - 1.0) > 0.05)[0][-1]]
    assert t_dist < 0.4, t_dist   # triple pole at -20 rad/s: about 7 / 20 s to 5 % of the peak
    assert t_ref > 0.7, t_ref
    assert t_ref > 2.5 * t_dist
    # the integral removes the steady error of a constant disturbance
    assert abs(e[-1]) < 0.01 * np.max(np.abs(e))


@pytest.mark.parametrize("order", [2, 3])
def test_real_yaw_follows_nominal_model(order):
    # Drive the virtual model (3) with a set-point step, fly it with NMFC, and identify (3)
    # from the real yaw: the identified parameters are the nominal ones (either order: the
    # feedforward is the model's r_dot, the feedback its (psi, r)).
    from longtake.control.virtual_model import VirtualModelParams, heading_model, simulate_discrete, zoh_discretise
    params = VirtualModelParams() if order == 2 else VirtualModelParams.third_order()
    t = np.arange(0.0, 3.0, T_S)
    u = np.where(t >= 0.2, 0.5, 0.0)
    fast = zoh_discretise(heading_model(params), T_S)
    x, z = simulate_discrete(fast, np.zeros(order), u)
    ref = {"psi": z[:, 0], "r": z[:, 1], "r_dot": z[:, 2]}
    psi = fly_yaw(ref, NMFCGains(), lambda tt: 0.0)
    est = identify_second_order(t, u, psi, VirtualModelParams(6.0, 1.0, order))
    assert est.omega_n == pytest.approx(params.omega_n, rel=0.02)
    assert est.zeta == pytest.approx(params.zeta, rel=0.02)


@pytest.mark.parametrize("motor_tau", [0.0, 0.0125, 0.02])
def test_default_gains_stable_with_motor_lag(motor_tau):
    roots = np.roots(NMFCGains().characteristic_polynomial(motor_tau))
    assert np.all(roots.real < 0.0)


def test_from_bandwidth_places_poles():
    g = NMFCGains.from_bandwidth(20.0)
    np.testing.assert_allclose(np.sort(np.roots(g.characteristic_polynomial()).real), [-20, -20, -20], atol=1e-3)
    g2 = NMFCGains.from_bandwidth(20.0, integral=False)
    np.testing.assert_allclose(np.roots(g2.characteristic_polynomial()).real, [-20, -20], atol=1e-5)


def test_saturation_and_validation():
    g = NMFCGains(tau_max=0.01)
    n = NMFCYaw(g, T_S)
    assert abs(n.step(1.0, 0.0, 0.0, 0.0, 0.0)) == pytest.approx(0.01)
    with pytest.raises(HeadingControlError):
        NMFCGains(k_psi=-1.0)
    with pytest.raises(HeadingControlError):
        NMFCGains(k_psi=1.0, k_r=1.0, k_i=5.0)
    assert NMFCGains().i_zz == I_ZZ_BEBOP2


def test_wrapped_measurement_gives_the_same_torque():
    # the law alone (no yaw limits: 0.05 rad of error asks 60 rad/s^2, beyond the vehicle's 17.5)
    a, b = NMFCYaw(limits=None), NMFCYaw(limits=None)
    psi_ref = 2 * np.pi + 0.3          # unwrapped reference after a full turn
    tau_a = a.step(psi_ref, 0.1, 0.0, 2 * np.pi + 0.25, 0.1)
    tau_b = b.step(psi_ref, 0.1, 0.0, 0.25, 0.1)   # the same yaw, wrapped
    assert tau_a == pytest.approx(tau_b, rel=1e-9)
    assert tau_a == pytest.approx(NMFCGains().i_zz * (NMFCGains().k_psi * 0.05 + NMFCGains().k_i * 0.05 * T_S), rel=1e-9)


def test_mujoco_yaw_loop_follows_nominal_model():
    """Identify (3) from the simulated drone's yaw loop: MuJoCo Bebop 2 (20 ms motor lag) with the
    flight controller's attitude loop taking the NMFC torque; the fit is the nominal model."""
    import mujoco

    from longtake.control.flight_controller import FlightController, HeadingCommand, TrajectoryReference
    from longtake.control.virtual_model import VirtualModelParams, heading_model, simulate_discrete, zoh_discretise
    from longtake.sim.vehicle import Vehicle

    m = mujoco.MjModel.from_xml_path(str(__import__("pathlib").Path(__file__).parents[1] / "models" / "bebop2.xml"))
    d = mujoco.MjData(m)
    n_phys = int(round(T_S / m.opt.timestep))
    params = VirtualModelParams()
    t = np.arange(0.0, 3.0, T_S)
    u = np.where(t >= 0.2, 0.5, 0.0)
    _, z = simulate_discrete(zoh_discretise(heading_model(params), T_S), np.zeros(2), u)

    def fly(disturbance):
        v = Vehicle(m, d)
        v.reset(position=(0.0, 0.0, 2.0))
        fc, nmfc = FlightController(), NMFCYaw(NMFCGains(), T_S)
        hold = TrajectoryReference(np.array([0.0, 0.0, 2.0]), np.zeros(3), np.zeros(3), np.zeros(3))
        psi = np.empty(len(t))
        for l in range(len(t)):
            st = v.state()
            psi[l] = np.arctan2(st.R_world_body[1, 0], st.R_world_body[0, 0])
            tau = nmfc.step(z[l, 0], z[l, 1], z[l, 2], psi[l], st.omega_body[2])
            v.apply(fc.step(st, hold, HeadingCommand(z[l, 0], z[l, 1], z[l, 2], tau)))
            d.xfrc_applied[v.body_id, 5] = disturbance if t[l] >= 1.5 else 0.0
            v.step(n_phys)
        return np.unwrap(psi)

    clean = fly(0.0)
    est = identify_second_order(t, u, clean)
    assert est.omega_n == pytest.approx(params.omega_n, rel=0.03)
    assert est.zeta == pytest.approx(params.zeta, rel=0.03)
    e = fly(0.02) - clean
    t_dist = settle_time(t, e, 0.05, 1.5)
    assert t_dist < 0.5, t_dist   # vs ~1 s for the reference response (test above)
