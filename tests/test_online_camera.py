"""The camera references an online flight publishes (``longtake.online.camera``): C2 at every switch."""
from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from longtake.online.camera import BLEND_MIN_S, PublishedCamera
from longtake.planning.camera import camera_reference, leg_min_durations
from longtake.planning.preprocess import clamp_leg_speeds
from longtake.planning.receding_horizon import plan_receding_horizon

ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture(scope="module")
def two_references():
    """example1's references on two different trajectories (N_H = 3 and the whole plan): they
    differ on the smooth leg W1 -> W2 (a different duration and end state)."""
    from longtake.scenario import load_scenario

    plan = load_scenario(ROOT / "scenarios" / "example1.yaml").plan
    vl, cam = clamp_leg_speeds(plan), leg_min_durations(plan)
    a = plan_receding_horizon(plan, 3, vl, cam).trajectory
    b = plan_receding_horizon(plan, None, vl, cam).trajectory
    return plan, camera_reference(plan, a), camera_reference(plan, b)


def _states(cam, t):
    return np.concatenate([np.asarray(cam.heading_state(t)), np.asarray(cam.elevation_state(t))], axis=-1)


def _within(plan, ref_new, delta: dict, t_s: float, T: float) -> bool:
    """Whether a correction of duration T from the differences ``delta`` at t_s to ``ref_new``
    keeps the camera rate within max(limit, ref_new's own rate there, the rate at the switch)."""
    from longtake.online.camera import _correction

    tau = np.linspace(0.0, T, 4001)
    own = {a: np.asarray(getattr(ref_new, f"{a}_state")(t_s + tau))[:, 1] for a in delta}
    rate = max(np.max(np.abs(own[a] + np.polynomial.polynomial.polyval(tau, _correction(delta[a], T)[1])))
               for a in delta)
    first = max(abs(own[a][0] + delta[a][1]) for a in delta)
    return rate <= max(plan.limits.camera_rate_max, max(np.max(np.abs(own[a])) for a in delta), first) * (1 + 1e-9)


@pytest.mark.parametrize("where", ["mid smooth leg", "largest difference"])
def test_a_switch_keeps_the_past_is_c2_and_ends_on_the_new_reference(two_references, where):
    """Mid smooth leg W1 -> W2 (1.4 deg apart: the 1 s floor), and where the two references
    differ most (26 deg, on W4 -> W5: a longer correction, sized by the camera-rate rule)."""
    plan, ref_a, ref_b = two_references
    if where == "mid smooth leg":
        t_s = float(0.5 * (ref_a.knots[1] + ref_a.knots[2]))
    else:
        t = np.linspace(0.0, min(ref_a.duration, ref_b.duration), 3001)
        t_s = float(t[np.argmax(np.abs(ref_a.heading(t) - ref_b.heading(t)))])
    assert abs(float(ref_a.heading(t_s)) - float(ref_b.heading(t_s))) > math.radians(1.0)  # a real switch
    pub = PublishedCamera(ref_a, plan.limits.camera_rate_max)
    sp = pub.publish(t_s, ref_b)
    assert sp.blend_s >= BLEND_MIN_S
    assert (sp.blend_s > BLEND_MIN_S) == (where == "largest difference")
    before = np.linspace(0.0, t_s, 400, endpoint=False)
    assert np.array_equal(_states(pub, before), _states(ref_a, before))  # the past stands, bit for bit
    # C2 at the switch: angle, rate and acceleration of both axes equal on both sides
    left, right = _states(ref_a, np.array([t_s]))[0], _states(pub, np.array([t_s]))[0]
    assert np.allclose(left, right, rtol=0, atol=1e-9)
    after = np.linspace(t_s + sp.blend_s, ref_b.duration + 2.0, 400)
    assert np.array_equal(_states(pub, after), _states(ref_b, after))  # then the new reference exactly
    # over the correction the camera turns no faster than the limit, or than the new references
    # themselves there, or than at the switch (a grid other than the one the duration was sized on)
    during = np.linspace(t_s, t_s + sp.blend_s, 7919)
    rate = np.maximum(np.abs(pub.heading(during, 1)), np.abs(pub.elevation(during, 1)))
    own = np.maximum(np.abs(ref_b.heading(during, 1)), np.abs(ref_b.elevation(during, 1)))
    assert rate.max() <= max(plan.limits.camera_rate_max, own.max(), rate[0]) * (1 + 1e-3)
    # and it is the shortest such duration (of the candidates): 25 % shorter breaks the rule or
    # the 1 s floor
    assert sp.blend_s == BLEND_MIN_S or not _within(plan, ref_b, sp.delta, t_s, sp.blend_s / 1.25)
    # the report says what the switch did
    (rep,) = pub.report()
    assert rep["t_s"] == t_s and rep["blend_s"] == sp.blend_s
    assert rep["heading_deg"] == pytest.approx(math.degrees(float(ref_a.heading(t_s)) - float(ref_b.heading(t_s))))


def test_a_switch_to_the_same_reference_changes_nothing(two_references):
    plan, ref_a, _ = two_references
    pub = PublishedCamera(ref_a, plan.limits.camera_rate_max)
    sp = pub.publish(3.0, ref_a)
    assert sp.blend_s == 0.0
    t = np.linspace(0.0, ref_a.duration + 1.0, 500)
    assert np.array_equal(_states(pub, t), _states(ref_a, t))
    with pytest.raises(ValueError, match="before the last one"):
        pub.publish(2.0, ref_a)


def test_switches_chain_c2(two_references):
    """Three switches back and forth, the later ones inside the earlier corrections: C2 at each."""
    plan, ref_a, ref_b = two_references
    pub = PublishedCamera(ref_a, plan.limits.camera_rate_max)
    times = (2.0, 2.4, 5.0)
    for t_s, ref in zip(times, (ref_b, ref_a, ref_b)):
        left = _states(pub, np.array([t_s]))[0]
        pub.publish(t_s, ref)
        right = _states(pub, np.array([t_s]))[0]
        assert np.allclose(left, right, rtol=0, atol=1e-9), t_s
