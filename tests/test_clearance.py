"""The vehicle's clearance above the ground (sim/clearance.py; metrics.json ``flight.min_height_m``,
``flight.ground_contact``): the hull's lowest point against MuJoCo's own distance, known answers."""
from __future__ import annotations

import dataclasses

import mujoco
import numpy as np
import pytest

from longtake.control.flight_controller import (FlightController, FlightControllerParams, HeadingCommand,
                                                TrajectoryReference)
from longtake.flight.loop import FlightLoop, HeadingSchedule
from longtake.flight.score import ground_clearance
from longtake.sim.clearance import GROUND_GEOM, VehicleHull, ground_height, hull_lowest_z, vehicle_hull
from longtake.sim.errors import FlightError
from longtake.sim.vehicle import Vehicle
from longtake.sim.world import build_world

SHAPES_XML = """
<mujoco>
  <worldbody>
    <geom name="ground" type="plane" size="10 10 0.1" pos="0 0 0.25"/>
    <body name="thing" pos="0 0 1">
      <freejoint/>
      <geom name="box" type="box" size="0.3 0.1 0.05" pos="0.2 -0.1 0.05" euler="0.3 0.2 0.1"/>
      <geom name="visual" type="sphere" contype="0" conaffinity="0" size="5"/>
      <body name="arm" pos="0.1 0.3 0" euler="0 0.5 0.2">
        <geom name="sphere" type="sphere" size="0.07" pos="0.3 0 0"/>
        <geom name="capsule" type="capsule" size="0.03 0.2" pos="0 0.1 0.1" euler="0.7 0 0"/>
        <geom name="cylinder" type="cylinder" size="0.08 0.05" pos="-0.2 0 0" euler="0 1.1 0"/>
        <geom name="ellipsoid" type="ellipsoid" size="0.15 0.05 0.1" pos="0 -0.2 -0.1" euler="0.4 0.3 0.2"/>
      </body>
    </body>
  </worldbody>
</mujoco>
"""


def _random_poses(model, data, body: str, n: int, z_range, seed: int):
    """Seeded random poses of a free body: (qpos views set, body id) per pose, kinematics done."""
    rng = np.random.default_rng(seed)
    bid = model.body(body).id
    adr = model.jnt_qposadr[model.body_jntadr[bid]]
    for _ in range(n):
        q = rng.normal(size=4)
        data.qpos[adr:adr + 3] = [*rng.uniform(-3.0, 3.0, size=2), rng.uniform(*z_range)]
        data.qpos[adr + 3:adr + 7] = q / np.linalg.norm(q)
        mujoco.mj_kinematics(model, data)
        yield bid


def _distance(model, data, g1: int, g2: int) -> float:
    return float(mujoco.mj_geomDistance(model, data, g1, g2, 10.0, np.zeros(6)))


def test_the_hull_lowest_point_is_mujocos_distance_to_the_ground():
    """At 300 seeded poses of the Bebop 2 in longtake's world (heights 0.02-0.6 m: some touch, some
    sink into the ground) the closed form equals MuJoCo's signed hull-ground distance to 1e-12 m."""
    model = build_world(n_buildings=0)
    data = mujoco.MjData(model)
    hull = vehicle_hull(model, "bebop2")
    assert hull.names == ("hull",) and ground_height(model) == 0.0
    gh, gg = model.geom("hull").id, model.geom(GROUND_GEOM).id
    err, below = [], 0
    for bid in _random_poses(model, data, "bebop2", 300, (0.02, 0.6), seed=1):
        d = _distance(model, data, gh, gg)
        below += d < 0
        err.append(hull_lowest_z(hull, data.xpos[bid], data.xmat[bid].reshape(3, 3)) - d)
    assert below > 20                 # the check covers penetration, not only clearance
    assert np.max(np.abs(err)) < 1e-12
    # level at 1 m: the box (half height 0.035 m, 0.01 m below the body origin) ends at 0.955 m
    assert hull_lowest_z(hull, [0.0, 0.0, 1.0], np.eye(3)) == pytest.approx(0.955, abs=1e-15)


def test_every_supported_shape_in_a_rigid_subtree_against_mujoco():
    """Box, sphere, capsule, cylinder and ellipsoid, rotated and in a child body, over a plane at
    0.25 m: per geom and for the whole hull, the lowest point above the plane equals MuJoCo's
    distance to it (1e-9 m: the cylinder-plane distance is MuJoCo's, to its own rounding); the
    geom without contacts is left out."""
    model = mujoco.MjModel.from_xml_string(SHAPES_XML)
    data = mujoco.MjData(model)
    hull = vehicle_hull(model, "thing")
    assert hull.names == ("box", "sphere", "capsule", "cylinder", "ellipsoid")
    z0 = ground_height(model)
    assert z0 == 0.25
    ground = model.geom("ground").id
    singles = [dataclasses.replace(hull, names=(n,), types=hull.types[i:i + 1], size=hull.size[i:i + 1],
                                   pos_body=hull.pos_body[i:i + 1], R_body_geom=hull.R_body_geom[i:i + 1])
               for i, n in enumerate(hull.names)]
    worst = 0.0
    for bid in _random_poses(model, data, "thing", 200, (0.3, 1.5), seed=2):
        p, R = data.xpos[bid], data.xmat[bid].reshape(3, 3)
        d = [_distance(model, data, model.geom(n).id, ground) for n in hull.names]
        z = [hull_lowest_z(s, p, R) - z0 for s in singles]
        worst = max(worst, float(np.max(np.abs(np.subtract(z, d)))))
        assert hull_lowest_z(hull, p, R) - z0 == pytest.approx(min(d), abs=1e-9)
    assert worst < 1e-9
    # vectorised over rows: the same numbers as one pose at a time
    P, Rs = np.random.default_rng(3).normal(size=(5, 3)), np.stack([np.eye(3)] * 5)
    np.testing.assert_array_equal(hull_lowest_z(hull, P, Rs), [hull_lowest_z(hull, P[i], Rs[i]) for i in range(5)])


def test_a_hull_without_a_closed_form_is_refused():
    with pytest.raises(ValueError, match=r"'m'.*supported: box, sphere"):
        VehicleHull(("m",), np.array([int(mujoco.mjtGeom.mjGEOM_MESH)]), np.zeros((1, 3)), np.zeros((1, 3)),
                    np.eye(3)[None])


def _loop(z0: float, z_ref: float):
    model = build_world(n_buildings=0)
    vehicle = Vehicle(model, mujoco.MjData(model))
    fc = FlightController(FlightControllerParams(mass=vehicle.mass, dt=0.005))
    hold = TrajectoryReference.hold(np.array([0.0, 0.0, z_ref]))
    loop = FlightLoop(vehicle, fc, control_dt=0.005, reference=lambda t: hold,
                      hooks=[HeadingSchedule(lambda t: HeadingCommand(0.0, 0.0, 0.0))])
    loop.reset(position=(0.0, 0.0, z0))
    return model, vehicle, loop


def test_hover_clearance_and_a_descent_into_the_ground():
    """Hovering at 1 m for 0.5 s the lowest point is the level hull's, 0.955 m (to the hover's
    drift, < 1 mm), with no contact; told to hold 0.5 m below the ground from 0.4 m up, the
    vehicle is stopped by a contact with the ground, which the metric reports, its rows ending
    within the last control step's fall above it."""
    model, vehicle, loop = _loop(1.0, 1.0)
    rec = loop.fly(0.5)
    m = ground_clearance(rec, vehicle_hull(model, "bebop2"), ground_height(model))
    assert m["min_height_m"] == pytest.approx(0.955, abs=1e-3) and m["ground_contact"] is False

    model, vehicle, loop = _loop(0.4, -0.5)
    with pytest.raises(FlightError) as err:
        loop.fly(5.0)
    e = err.value
    assert e.kind == "contact" and e.touched == GROUND_GEOM
    m = ground_clearance(e.log, vehicle_hull(model, "bebop2"), ground_height(model), e)
    assert m["ground_contact"] is True
    v_down = -float(e.log.velocity[-1, 2])
    assert 0.0 <= m["min_height_m"] <= v_down * 0.005 + 1e-3
    assert m["min_height_t_s"] == pytest.approx(e.log.t[-1])
    # without a ground (the vehicle's file alone) there is no clearance to speak of
    assert ground_clearance(e.log, vehicle_hull(model, "bebop2"), None)["min_height_m"] is None
