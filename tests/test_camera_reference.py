"""Camera references (Sec. II): known answers for every mode, continuity, unwrapping, holds and
the camera-rate lower bound. Trajectories are built by hand with quintic_hermite."""
from __future__ import annotations

import math

import numpy as np
import pytest

from longtake.planning import AngleBehaviour, AngleMode, FlightPlan, Limits, PiecewisePolynomial, PlanError, Waypoint, quintic_hermite
from longtake.planning.camera import camera_reference, leg_min_durations, max_rates
from longtake.planning.camera.direction import BLEND_SPEED as HOLD_SPEED, BLEND_STEEP as HOLD_STEEP

D = math.radians
Z3 = np.zeros(3)


def traj(P, V, T, A=None) -> PiecewisePolynomial:
    """Quintic Hermite pieces through positions P with velocities V (accelerations A, default 0)."""
    P, V = np.asarray(P, float), np.asarray(V, float)
    A = np.zeros_like(P) if A is None else np.asarray(A, float)
    C = np.stack([quintic_hermite(P[i], V[i], A[i], P[i + 1], V[i + 1], A[i + 1], T[i]) for i in range(len(T))])
    return PiecewisePolynomial(np.asarray(T, float), C)


def beh(mode, **kw) -> AngleBehaviour:
    return AngleBehaviour(AngleMode(mode), **kw)


def plan_of(P, headings, elevations, types=None, h0=0.0, e0=0.0, pois=None, limits=None, smooth_order=3) -> FlightPlan:
    """A plan through P; smooth_order 3 (the paper's cubic) unless a test asks for the quintic."""
    n = len(P)
    types = types or ["stop"] + ["lock"] * (n - 2) + ["stop"]
    wps = [Waypoint("W0", P[0])]
    for i in range(1, n):
        wps.append(
            Waypoint(
                f"W{i}", P[i], types[i], radius=1.0 if types[i] == "autonext" else None, speed=2.0,
                heading=headings[i - 1], elevation=elevations[i - 1],
            )
        )
    return FlightPlan(tuple(wps), limits=limits or Limits(), initial_heading=h0, initial_elevation=e0, pois=pois or {},
                      smooth_order=smooth_order)


def inside(ref, i, n=101):
    """Times strictly inside leg i."""
    return np.linspace(ref.knots[i], ref.knots[i + 1], n + 2)[1:-1]


# ------------------------------------------------------------------ constant and ramp
def test_constant_and_ramp_known_answers_and_full_turn_unwrap():
    P = [[0, 0, 2], [4, 0, 2], [8, 0, 2], [12, 0, 2], [16, 0, 2]]
    V = [Z3, [1, 0, 0], [1, 0, 0], [1, 0, 0], Z3]
    T = [4.0, 5.0, 8.0, 3.0]
    hd = [beh("constant", value=D(30)), beh("ramp", end=D(90)), beh("ramp", start=0.0, end=D(360)), beh("constant", value=0.0)]
    el = [beh("constant", value=D(-10)), beh("ramp", end=D(5)), beh("constant", value=0.0), beh("constant", value=0.0)]
    ref = camera_reference(plan_of(P, hd, el), traj(P, V, T))
    t0 = inside(ref, 0)
    np.testing.assert_allclose(ref.heading(t0), D(30), atol=1e-12)
    np.testing.assert_allclose(ref.heading(t0, 1), 0.0, atol=1e-12)
    # ramp from the previous end (30 deg) to 90 deg: slope 60 deg / 5 s
    t1 = inside(ref, 1)
    np.testing.assert_allclose(ref.heading(t1), D(30) + D(60) * (t1 - 4.0) / 5.0, atol=1e-12)
    np.testing.assert_allclose(ref.heading(t1, 1), D(60) / 5.0, atol=1e-12)
    np.testing.assert_allclose(ref.heading(t1, 2), 0.0, atol=1e-12)
    np.testing.assert_allclose(ref.elevation(t1, 1), D(15) / 5.0, atol=1e-12)
    # the full turn: 0 (nearest 90 deg: 0, not 360) -> 360 deg, then constant 0 seen as 360 deg
    t2 = inside(ref, 2)
    np.testing.assert_allclose(ref.heading(t2), 2 * math.pi * (t2 - 9.0) / 8.0, atol=1e-12)
    np.testing.assert_allclose(ref.leg_end_values("heading")[2], [0.0, 2 * math.pi], atol=1e-12)
    np.testing.assert_allclose(ref.heading(inside(ref, 3)), 2 * math.pi, atol=1e-12)
    # no 2 pi jump anywhere over the turn (dense samples, step < rate * dt + tiny)
    ts = np.linspace(9.0, 17.0, 8001)
    assert np.max(np.abs(np.diff(ref.heading(ts)))) < (2 * math.pi / 8.0) * 1e-3 * 1.0001
    # max_rates per leg: exact for constant and ramp
    r = max_rates(ref, per_axis=True)
    np.testing.assert_allclose(r[:, 0], [0.0, D(12), 2 * math.pi / 8.0, 0.0], atol=1e-12)
    np.testing.assert_allclose(r[:, 1], [0.0, D(3), 0.0, 0.0], atol=1e-12)
    np.testing.assert_allclose(max_rates(ref), np.max(r, axis=1))


def test_ramp_without_start_takes_the_short_way():
    P = [[0, 0, 2], [4, 0, 2]]
    ref = camera_reference(
        plan_of(P, [beh("ramp", end=D(-170))], [beh("constant", value=0.0)], h0=D(170)), traj(P, [Z3, Z3], [5.0])
    )
    # 170 -> -170 the short way is +20 deg, ending at 190 deg
    np.testing.assert_allclose(ref.leg_end_values("heading")[0], [D(170), D(190)], atol=1e-12)


def test_outside_the_flight_angles_hold_and_derivatives_vanish():
    P = [[0, 0, 2], [4, 0, 2]]
    ref = camera_reference(plan_of(P, [beh("ramp", end=D(45))], [beh("ramp", end=D(-20))]), traj(P, [Z3, Z3], [5.0]))
    assert ref.heading(-1.0) == pytest.approx(0.0) and ref.heading(9.0) == pytest.approx(D(45))
    assert ref.heading(9.0, 1) == 0.0 and ref.elevation(-1.0, 1) == 0.0
    assert isinstance(ref.heading(2.0), float)
    z = ref.heading_state(np.array([1.0, 2.0]))
    assert z.shape == (2, 3)
    np.testing.assert_allclose(z[:, 1], D(45) / 5.0, atol=1e-12)
    with pytest.raises(ValueError):
        ref.heading(1.0, 3)


# ------------------------------------------------------------------ POI and tangent
def _curvy():
    P = [[0, 0, 3], [10, 2, 5], [16, 10, 6], [10, 18, 4]]
    V = [Z3, [3, 1.0, 0.5], [0.5, 3, 0.2], Z3]
    A = [Z3, [0.2, 0.5, 0.0], [-0.6, 0.3, 0.0], Z3]
    return P, traj(P, V, [5.0, 4.0, 5.0], A)


def test_poi_direction_exact_at_sample_points_with_derivatives():
    P, tr = _curvy()
    poi = np.array([6.0, 9.0, 0.5])
    hd = [beh("poi", poi="s", poi_position=poi)] * 3
    el = [beh("poi", poi="s", poi_position=poi)] * 3
    ref = camera_reference(plan_of(P, hd, el, pois={"s": poi}), tr)
    t = np.linspace(0.0, tr.duration, 457)
    d = poi - tr(t)
    want_h = np.arctan2(d[:, 1], d[:, 0])
    want_e = np.arctan2(d[:, 2], np.hypot(d[:, 0], d[:, 1]))
    got_h = ref.heading(t)
    np.testing.assert_allclose(np.angle(np.exp(1j * (got_h - want_h))), 0.0, atol=1e-12)
    np.testing.assert_allclose(ref.elevation(t), want_e, atol=1e-12)
    # analytic derivatives against central differences (h = 1e-5 s: truncation ~1e-10)
    tt = np.linspace(0.3, tr.duration - 0.3, 37)
    tt = tt[np.min(np.abs(tt[:, None] - tr.knots[None, :]), axis=1) > 1e-3]
    h = 1e-5
    for f in (ref.heading, ref.elevation):
        np.testing.assert_allclose(f(tt, 1), (f(tt + h) - f(tt - h)) / (2 * h), atol=2e-7)
        np.testing.assert_allclose(f(tt, 2), (f(tt + h, 1) - f(tt - h, 1)) / (2 * h), atol=2e-6)


def test_tangent_equals_velocity_azimuth_and_climb_angle():
    P, tr = _curvy()
    hd = [beh("tangent")] * 3
    el = [beh("tangent")] * 3
    ref = camera_reference(plan_of(P, hd, el), tr)
    t = np.linspace(0.0, tr.duration, 601)
    v = tr(t, 1)
    hs = np.hypot(v[:, 0], v[:, 1])
    ok = hs > 2 * HOLD_SPEED
    want_h = np.arctan2(v[:, 1], v[:, 0])
    np.testing.assert_allclose(np.angle(np.exp(1j * (ref.heading(t) - want_h)))[ok], 0.0, atol=1e-12)
    np.testing.assert_allclose(ref.elevation(t)[ok], np.arctan2(v[:, 2], hs)[ok], atol=1e-12)
    tt = t[ok & (t > 0.2) & (t < tr.duration - 0.2)]
    tt = tt[np.min(np.abs(tt[:, None] - tr.knots[None, :]), axis=1) > 1e-3]
    h = 1e-5
    for f in (ref.heading, ref.elevation):
        np.testing.assert_allclose(f(tt, 1), (f(tt + h) - f(tt - h)) / (2 * h), atol=2e-6)
        np.testing.assert_allclose(f(tt, 2), (f(tt + h, 1) - f(tt - h, 1)) / (2 * h), atol=2e-5)
    # the heading is continuous over the whole flight (no 2 pi jumps)
    ts = np.linspace(0.0, tr.duration, 20001)
    assert np.max(np.abs(np.diff(ref.heading(ts)))) < 0.05


def _no_jumps(ref, i, n=200001):
    """Inside leg i the heading and elevation move by at most their exact largest rate times the
    sample step (no jump), and their rates are continuous (steps bounded by the acceleration)."""
    t = np.linspace(ref.knots[i], ref.knots[i + 1], n)
    dt = t[1] - t[0]
    r = max_rates(ref, per_axis=True)[i]
    for a, f in enumerate((ref.heading, ref.elevation)):
        assert np.max(np.abs(np.diff(f(t)))) <= r[a] * dt * (1 + 1e-6) + 1e-12
        assert np.max(np.abs(f(t, 1))) <= r[a] * (1 + 1e-9) + 1e-12
        acc = np.abs(f(t, 2))
        assert np.max(np.abs(np.diff(f(t, 1)))) <= np.max(acc) * dt * 1.01 + 1e-9


def test_tangent_blended_where_speed_vanishes():
    P, tr = _curvy()
    ref = camera_reference(plan_of(P, [beh("tangent")] * 3, [beh("constant", value=0.0)] * 3), tr)
    # leg 3 ends at a stop: once the horizontal speed drops below HOLD_SPEED, the heading eases
    # out of the tangent's angle and rate to rest; C2, so no jump anywhere
    t = np.linspace(tr.knots[2], tr.knots[3], 200001)
    v = tr(t, 1)
    slow = np.hypot(v[:, 0], v[:, 1]) < HOLD_SPEED
    k = int(np.argmax(slow & (t > tr.knots[2] + 1.0)))  # first slow sample near the end
    assert 0 < k and slow[k:].all()
    np.testing.assert_allclose(ref.heading(t[-1], 1), 0.0, atol=1e-10)  # an exact zero, up to rounding
    np.testing.assert_allclose(ref.heading(t[-1], 2), 0.0, atol=1e-10)  # an exact zero, up to rounding
    assert abs(ref.heading(t[k - 1]) - ref.heading(t[k])) < 1e-4
    assert abs(ref.heading(t[k - 1], 1) - ref.heading(t[k], 1)) < 1e-3
    # where the horizontal speed is well above the threshold, the heading is the tangent's
    fast = np.hypot(v[:, 0], v[:, 1]) > 1.01 * HOLD_SPEED
    fast &= np.hypot(v[:, 0], v[:, 1]) ** 2 > 1.01 * (HOLD_SPEED**2 + HOLD_STEEP**2 * np.sum(v * v, axis=1))
    np.testing.assert_allclose(np.angle(np.exp(1j * (ref.heading(t[fast]) - np.arctan2(v[fast, 1], v[fast, 0])))),
                               0.0, atol=1e-9)
    # leg 1 starts from a stop: the heading starts from W0's at rest and blends into the tangent
    np.testing.assert_allclose(ref.heading(np.array([0.0, 1e-9]), 1), 0.0, atol=1e-6)
    for i in range(3):
        _no_jumps(ref, i)


def test_tangent_heading_on_a_vertical_leg_holds_the_previous_value():
    P = [[0, 0, 2], [0, 0, 8]]
    ref = camera_reference(plan_of(P, [beh("tangent")], [beh("tangent")], h0=D(45)), traj(P, [Z3, Z3], [4.0]))
    t = inside(ref, 0)
    np.testing.assert_allclose(ref.heading(t), D(45), atol=0.0)
    v = np.linalg.norm(traj(P, [Z3, Z3], [4.0])(t, 1), axis=1)
    np.testing.assert_allclose(ref.elevation(t)[v > HOLD_SPEED], math.pi / 2, atol=1e-12)


def test_tangent_heading_blended_on_a_nearly_vertical_climb():
    # a climb within 6 deg of the vertical: the azimuth of the small drift is not a direction
    # to film along; the heading is blended, C2 and within its exact largest rate, into the
    # velocity's azimuth once the climb flattens to 45 deg
    P = [[0, 0, 2], [0.3, 0.2, 10], [8.3, 0.2, 18]]
    V = [Z3, [2.0, 0, 2.0], Z3]
    tr = traj(P, V, [5.0, 6.0])
    ref = camera_reference(plan_of(P, [beh("tangent")] * 2, [beh("tangent")] * 2, h0=D(-60)), tr)
    t = inside(ref, 0)
    v = tr(t, 1)
    steep = np.hypot(v[:, 0], v[:, 1]) ** 2 < HOLD_SPEED**2 + HOLD_STEEP**2 * np.sum(v * v, axis=1)
    k = int(np.argmin(steep))
    assert k > 2 and steep[:k].all()
    # from the stop at W0 it starts at rest (where the drone departs, not W0's -60 deg: that
    # step is the plan's, reported by camera_steps)
    assert ref.heading(0.0, 1) == 0.0 and ref.heading(0.0, 2) == 0.0
    from longtake.planning.camera import camera_steps

    steps = camera_steps(plan_of(P, [beh("tangent")] * 2, [beh("tangent")] * 2, h0=D(-60)), ref)
    assert [(st.name, st.axis) for st in steps if st.axis == "heading"] == [("W0", "heading")]
    clear = np.hypot(v[:, 0], v[:, 1]) ** 2 > 1.01 * (HOLD_SPEED**2 + HOLD_STEEP**2 * np.sum(v * v, axis=1))
    assert clear.sum() > 10
    dh = ref.heading(t[clear]) - np.arctan2(v[clear, 1], v[clear, 0])
    np.testing.assert_allclose(np.angle(np.exp(1j * dh)), 0.0, atol=1e-9)
    for i in range(2):
        _no_jumps(ref, i)
    t1 = inside(ref, 1)[10:-10]
    v1 = tr(t1, 1)
    np.testing.assert_allclose(np.angle(np.exp(1j * (ref.heading(t1) - np.arctan2(v1[:, 1], v1[:, 0])))), 0.0,
                               atol=1e-12)


def test_poi_heading_unwrapped_around_a_full_orbit():
    R = 12.0
    ang = np.linspace(0.0, 2 * math.pi, 7)
    P = np.stack([R * np.cos(ang), R * np.sin(ang), np.full(7, 5.0)], axis=1)
    P[-1, :2] += [0.0, 0.5]  # end 0.5 m off the start (consecutive waypoints differ anyway)
    Vt = np.stack([-np.sin(ang), np.cos(ang), np.zeros(7)], axis=1) * 3.0
    Vt[0] = Vt[-1] = 0.0
    poi = np.array([0.0, 0.0, 1.0])
    n = 6
    ref = camera_reference(
        plan_of(P, [beh("poi", poi="c", poi_position=poi)] * n, [beh("poi", poi="c", poi_position=poi)] * n, pois={"c": poi}),
        traj(P, Vt, [5.0] * n),
    )
    ts = np.linspace(0.0, ref.duration, 30001)
    h = ref.heading(ts)
    assert np.max(np.abs(np.diff(h))) < 0.01
    assert h[-1] - h[0] == pytest.approx(2 * math.pi, abs=0.05)  # one turn, counter-clockwise


# ------------------------------------------------------------------ smooth
def _smooth_flight():
    """Four legs: tangent, smooth, POI, smooth to a final heading (south) and elevation (0)."""
    P, tr = _curvy()
    P2 = P + [[6, 24, 4]]
    V = [Z3, [3, 1.0, 0.5], [0.5, 3, 0.2], [-2, 1, 0], Z3]
    A = [Z3, [0.2, 0.5, 0.0], [-0.6, 0.3, 0.0], [0.1, 0.1, 0], Z3]
    tr2 = traj(P2, V, [5.0, 4.0, 5.0, 4.0], A)
    poi = np.array([20.0, 14.0, 1.0])
    hd = [beh("tangent"), beh("smooth"), beh("poi", poi="s", poi_position=poi), beh("smooth", end=D(-90))]
    el = [beh("constant", value=D(-10)), beh("smooth"), beh("poi", poi="s", poi_position=poi), beh("smooth", end=0.0)]
    return P2, tr2, hd, el, poi


def test_smooth_cubic_continuity_of_angle_and_rate_at_leg_boundaries():
    P2, tr2, hd, el, poi = _smooth_flight()
    ref = camera_reference(plan_of(P2, hd, el, pois={"s": poi}), tr2)
    for axis in ("heading", "elevation"):
        for d in (0, 1):
            e = ref.leg_end_values(axis, d)
            np.testing.assert_allclose(e[:-1, 1], e[1:, 0], atol=1e-9, rtol=0)
        assert ref.leg_end_values(axis, 1)[-1, 1] == pytest.approx(0.0, abs=1e-12)
    end = ref.leg_end_values("heading")[-1, 1]
    assert math.remainder(end - D(-90), 2 * math.pi) == pytest.approx(0.0, abs=1e-12)
    assert abs(end - ref.leg_end_values("heading")[-1, 0]) <= math.pi  # the short way
    assert ref.leg_end_values("elevation")[-1, 1] == pytest.approx(0.0, abs=1e-12)
    # the smooth leg is a cubic: its third derivative is constant, so the second is linear
    t = inside(ref, 1, 9)
    a2 = ref.heading(t, 2)
    np.testing.assert_allclose(np.diff(a2, 2), 0.0, atol=1e-9)


def test_smooth_chain_shares_one_cubic_and_last_leg_eases_to_a_stop():
    P = [[0, 0, 2], [5, 0, 2], [10, 0, 2], [15, 0, 2], [20, 0, 2]]
    V = [Z3, [1, 0, 0], [1, 0, 0], [1, 0, 0], Z3]
    T = [4.0, 3.0, 5.0, 6.0]
    hd = [beh("ramp", end=D(40)), beh("smooth"), beh("smooth"), beh("constant", value=D(100))]
    el = [beh("constant", value=0.0), beh("smooth"), beh("smooth"), beh("smooth")]
    ref = camera_reference(plan_of(P, hd, el), traj(P, V, T))
    # heading chain over legs 1-2 (8 s): from 40 deg at 10 deg/s to 100 deg at rest
    e = ref.leg_end_values("heading")
    r = ref.leg_end_values("heading", 1)
    np.testing.assert_allclose([e[1, 0], r[1, 0], e[2, 1], r[2, 1]], [D(40), D(10), D(100), 0.0], atol=1e-12)
    np.testing.assert_allclose([e[1, 1], r[1, 1]], [e[2, 0], r[2, 0]], atol=1e-12)
    tt = inside(ref, 1, 5).tolist() + inside(ref, 2, 5).tolist()
    tau = np.array(tt) - 4.0
    c2 = (3 * D(60) - 2 * D(10) * 8.0) / 64.0
    c3 = (-2 * D(60) + D(10) * 8.0) / 512.0
    np.testing.assert_allclose(ref.heading(np.array(tt)), D(40) + D(10) * tau + c2 * tau**2 + c3 * tau**3, atol=1e-12)
    # elevation: smooth to the end of the flight from rest at 0 -> stays 0 with zero rate
    np.testing.assert_allclose(ref.elevation(np.linspace(4.0, 18.0, 50)), 0.0, atol=1e-12)


def test_smooth_last_leg_without_target_eases_out_of_its_start_rate():
    P = [[0, 0, 2], [5, 0, 2], [10, 0, 2]]
    ref = camera_reference(
        plan_of(P, [beh("ramp", end=D(30)), beh("smooth")], [beh("constant", value=0.0)] * 2),
        traj(P, [Z3, [1, 0, 0], Z3], [3.0, 4.0]),
    )
    e, r = ref.leg_end_values("heading"), ref.leg_end_values("heading", 1)
    np.testing.assert_allclose([r[1, 0], r[1, 1]], [D(10), 0.0], atol=1e-12)
    np.testing.assert_allclose(e[1, 1], D(30) + 0.5 * D(10) * 4.0, atol=1e-12)
    # a rest-to-rest cubic peaks at 1.5 times its mean rate
    ref2 = camera_reference(
        plan_of(P, [beh("constant", value=0.0), beh("smooth", end=D(60))], [beh("constant", value=0.0)] * 2),
        traj(P, [Z3, [1, 0, 0], Z3], [3.0, 4.0]),
    )
    assert max_rates(ref2)[1] == pytest.approx(1.5 * D(60) / 4.0, rel=1e-12)


def test_smooth_quintic_keeps_acceleration_continuous():
    """smooth_order=5: angle, rate and acceleration continuous at every leg boundary (1e-9), the
    end at rest (rate and acceleration 0), the transition a quintic (its second derivative a
    cubic: fourth differences vanish), and a rest-to-rest quintic peaks at 1.875x its mean rate."""
    P2, tr2, hd, el, poi = _smooth_flight()
    ref = camera_reference(plan_of(P2, hd, el, pois={"s": poi}, smooth_order=5), tr2)
    cubic = camera_reference(plan_of(P2, hd, el, pois={"s": poi}, smooth_order=3), tr2)
    for axis in ("heading", "elevation"):
        for d in (0, 1, 2):
            e = ref.leg_end_values(axis, d)
            np.testing.assert_allclose(e[:-1, 1], e[1:, 0], atol=1e-9, rtol=0)
        for d in (1, 2):
            assert ref.leg_end_values(axis, d)[-1, 1] == pytest.approx(0.0, abs=1e-12)
    # the cubic has an acceleration step where the tangent leg hands over to the smooth one
    ec = cubic.leg_end_values("heading", 2)
    assert abs(ec[0, 1] - ec[1, 0]) > 1e-3
    t = inside(ref, 1, 9)
    np.testing.assert_allclose(np.diff(ref.heading(t, 2), 4), 0.0, atol=1e-9)
    P3 = [[0, 0, 2], [5, 0, 2], [10, 0, 2]]
    ref3 = camera_reference(
        plan_of(P3, [beh("constant", value=0.0), beh("smooth", end=D(60))], [beh("constant", value=0.0)] * 2,
                smooth_order=5),
        traj(P3, [Z3, [1, 0, 0], Z3], [3.0, 4.0]),
    )
    assert max_rates(ref3)[1] == pytest.approx(1.875 * D(60) / 4.0, rel=1e-12)
    plan = plan_of(P3, [beh("constant", value=0.0), beh("smooth", end=D(60))], [beh("constant", value=0.0)] * 2,
                   limits=Limits(camera_rate_max=D(10)), smooth_order=5)
    np.testing.assert_allclose(leg_min_durations(plan), [0.0, 1.875 * 60 / 10], atol=1e-9)


# ------------------------------------------------------------------ lower bound, errors
def test_panorama_lower_bound_is_24_s():
    P = [[0, 0, 3], [0, 2, 3]]
    plan = plan_of(
        P, [beh("ramp", start=0.0, end=D(120))], [beh("constant", value=0.0)], limits=Limits(camera_rate_max=D(5))
    )
    np.testing.assert_allclose(leg_min_durations(plan), [24.0], rtol=1e-12)


def test_leg_min_durations_per_mode():
    rate = D(10)
    P = [[0, 0, 2], [10, 0, 2], [20, 0, 2], [30, 0, 2], [40, 0, 2], [40, 10, 2]]
    poi = np.array([20.0, 10.0, 2.0])
    hd = [
        beh("constant", value=D(50)),                # 0 s
        beh("ramp", end=D(-40)),                     # 50 -> -40: 90 deg -> 9 s
        beh("smooth", end=D(20)),                    # -40 -> 20: 1.5 * 60 deg -> 9 s
        beh("poi", poi="p", poi_position=poi),       # seen from (30,0): 135 deg, from (40,0): 153.43 deg
        beh("tangent"),                              # along +x (the stop at W4) then +y: 0 deg
    ]
    el = [beh("constant", value=0.0)] * 5
    types = ["stop", "lock", "lock", "lock", "stop", "stop"]
    plan = plan_of(P, hd, el, types=types, pois={"p": poi}, limits=Limits(camera_rate_max=rate))
    poi_exc = math.degrees(math.atan2(10.0, -20.0)) - 135.0
    np.testing.assert_allclose(leg_min_durations(plan), [0.0, 9.0, 9.0, poi_exc / 10.0, 0.0], atol=1e-9)
    # the tangent's corner at a lock waypoint: the bisector, half of the 90 deg turn on each leg
    plan2 = plan_of(P, [beh("tangent")] * 5, el, types=["stop", "lock", "lock", "lock", "lock", "stop"],
                    limits=Limits(camera_rate_max=rate))
    np.testing.assert_allclose(leg_min_durations(plan2), [0.0, 0.0, 0.0, 4.5, 4.5], atol=1e-9)


def test_trajectory_and_plan_must_agree():
    P = [[0, 0, 2], [4, 0, 2], [8, 0, 2]]
    plan = plan_of(P, [beh("tangent")] * 2, [beh("tangent")] * 2)
    with pytest.raises(PlanError, match="3 segments but the plan has 2 legs"):
        camera_reference(plan, traj(P + [[12, 0, 2]], [Z3] * 4, [1.0, 1.0, 1.0]))


def test_scenario_selects_the_smooth_transition():
    from pathlib import Path

    from longtake.errors import ScenarioError
    from longtake.scenario import parse_scenario

    text = (Path(__file__).resolve().parents[1] / "scenarios" / "outdoor_flight.yaml").read_text()
    assert parse_scenario(text).plan.smooth_order == 5            # default: quintic
    assert parse_scenario(text + "smooth_transition: cubic\n").plan.smooth_order == 3
    with pytest.raises(ScenarioError, match=r"^x.yaml: smooth_transition: expected one of cubic, quintic"):
        parse_scenario(text + "smooth_transition: spline\n", file="x.yaml")
