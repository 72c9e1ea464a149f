"""The Bebop 2 MJCF model, the standalone scene and the scenario world (issue #3)."""
from __future__ import annotations

import os

os.environ.setdefault("MUJOCO_GL", "egl")

import math  # noqa: E402

import mujoco  # noqa: E402
import numpy as np  # noqa: E402
import pytest  # noqa: E402

from longtake.control.mixer import MixerParams, allocation_matrix  # noqa: E402
from longtake.sim.world import MODELS_DIR, SCENE_LANDMARKS, build_world, poi_geom_name, world_spec  # noqa: E402

BEBOP2 = MODELS_DIR / "bebop2.xml"
SCENE = MODELS_DIR / "scene.xml"
POIS = {"statue": np.array([25.0, 12.0, 3.0]), "tower": np.array([-10.0, 30.0, 8.0])}


def _models():
    return {
        "bebop2.xml": mujoco.MjModel.from_xml_path(str(BEBOP2)),
        "scene.xml": mujoco.MjModel.from_xml_path(str(SCENE)),
        "world": build_world(POIS, seed=3),
        "world_quality": build_world(POIS, quality=True, seed=4),
    }


@pytest.mark.parametrize("name", ["bebop2.xml", "scene.xml", "world", "world_quality"])
def test_every_scene_steps_one_second_from_hover_without_warning(name):
    m = _models()[name]
    d = mujoco.MjData(m)
    mujoco.mj_resetDataKeyframe(m, d, m.key("hover").id)
    q0 = d.qpos.copy()
    n = int(round(1.0 / m.opt.timestep))
    mujoco.mj_step(m, d, n)
    assert [w.number for w in d.warning] == [0] * len(d.warning)
    assert d.time == pytest.approx(1.0)
    # The hover keyframe is an equilibrium: thrust = weight exactly, motors settled.
    assert np.max(np.abs(d.qpos - q0)) < 1e-9
    assert d.ncon == 0


def test_model_parameters_match_design_table():
    m = mujoco.MjModel.from_xml_path(str(BEBOP2))
    b = m.body("bebop2").id
    assert m.body_mass[b] == pytest.approx(0.5)
    assert m.body_subtreemass[b] == pytest.approx(0.5)   # visual geoms carry no mass
    np.testing.assert_allclose(m.body_inertia[b], [1.92e-3, 1.85e-3, 3.34e-3])
    assert m.jnt_type[m.joint("root").id] == mujoco.mjtJoint.mjJNT_FREE
    expected = {"fl": (0.088, 0.115), "fr": (0.088, -0.115), "rl": (-0.088, 0.115), "rr": (-0.088, -0.115)}
    signs = []
    for r, (x, y) in expected.items():
        np.testing.assert_allclose(m.site(f"rotor_{r}").pos, [x, y, 0.0])
        a = m.actuator(f"thrust_{r}")
        assert m.actuator_dyntype[a.id] == mujoco.mjtDyn.mjDYN_FILTEREXACT
        assert 0.0125 <= m.actuator_dynprm[a.id, 0] <= 0.033          # motor time constant [s]
        np.testing.assert_allclose(m.actuator_gear[a.id, :5], [0, 0, 1, 0, 0])
        assert abs(m.actuator_gear[a.id, 5]) == pytest.approx(0.016)
        signs.append(np.sign(m.actuator_gear[a.id, 5]))
        lo, hi = m.actuator_ctrlrange[a.id]
        assert lo == 0.0 and 4 * hi / (0.5 * 9.81) == pytest.approx(2.45, abs=0.01)  # thrust-to-weight
    # Diagonal rotors spin alike, neighbours oppositely: yaw signs (fl, fr, rl, rr) = (-, +, +, -).
    assert signs == [-1, 1, 1, -1]
    for s in ("gyro", "accelerometer", "body_quat"):
        assert m.sensor(s).id >= 0
    assert m.sensor("gyro").objid == m.site("imu").id


def test_actuators_produce_the_mixer_wrench():
    """Known answer: the model's rotor wrench equals the mixer's allocation matrix (same layout)."""
    m = mujoco.MjModel.from_xml_path(str(BEBOP2))
    d = mujoco.MjData(m)
    mujoco.mj_resetDataKeyframe(m, d, 0)
    T = np.array([1.0, 1.7, 0.6, 2.2])
    d.act[:4] = T
    mujoco.mj_forward(m, d)
    # At identity attitude body axes are world axes; qfrc_actuator on the free joint is
    # (force world, torque body) about the body origin (= centre of mass).
    f = d.qfrc_actuator[:6]
    expected = allocation_matrix(MixerParams()) @ T
    np.testing.assert_allclose([f[2], f[3], f[4], f[5]], expected, atol=1e-12)
    np.testing.assert_allclose(f[:2], 0.0, atol=1e-12)


def test_motor_lag_is_first_order_with_stated_time_constant():
    m = mujoco.MjModel.from_xml_path(str(BEBOP2))
    d = mujoco.MjData(m)
    mujoco.mj_resetDataKeyframe(m, d, 0)
    tau = m.actuator_dynprm[0, 0]
    d.act[:] = 1.0
    d.ctrl[:] = 2.0
    m.opt.gravity[:] = 0.0          # keep the body still enough; only the filter matters here
    mujoco.mj_step(m, d, int(round(tau / m.opt.timestep)))
    # After one time constant the exact first-order response is 1 + (1 - e^-1).
    np.testing.assert_allclose(d.act, 1.0 + (1.0 - math.exp(-1.0)), rtol=1e-9)


def test_camera_looks_along_body_x_with_z_up_at_identity_cam_quat():
    m = build_world(POIS)
    d = mujoco.MjData(m)
    mujoco.mj_resetDataKeyframe(m, d, 0)
    yaw = 0.7
    d.qpos[3:7] = [math.cos(yaw / 2), 0, 0, math.sin(yaw / 2)]
    cam = m.camera("onboard").id
    np.testing.assert_allclose(m.cam_quat[cam], [1, 0, 0, 0])
    assert m.cam_fovy[cam] == pytest.approx(50.0)
    assert m.body(m.cam_bodyid[cam]).name == "camera_mount"
    assert m.body_parentid[m.cam_bodyid[cam]] == m.body("bebop2").id
    mujoco.mj_forward(m, d)
    R = d.cam_xmat[cam].reshape(3, 3)
    np.testing.assert_allclose(-R[:, 2], [math.cos(yaw), math.sin(yaw), 0], atol=1e-12)  # look
    np.testing.assert_allclose(R[:, 1], [0, 0, 1], atol=1e-12)                          # up
    # Changing cam_quat at run time turns the camera (the virtual gimbal relies on it):
    # a rotation about the camera's +y (up) by +20 deg turns the view to the left.
    a = math.radians(20)
    m.cam_quat[cam] = [math.cos(a / 2), 0, math.sin(a / 2), 0]
    mujoco.mj_forward(m, d)
    look = -d.cam_xmat[cam].reshape(3, 3)[:, 2]
    np.testing.assert_allclose(look, [math.cos(yaw + a), math.sin(yaw + a), 0], atol=1e-12)
    # Off-screen buffer allows 1280x720 renders.
    assert m.vis.global_.offwidth >= 1280 and m.vis.global_.offheight >= 720


def test_sensors_read_the_state():
    m = build_world()
    d = mujoco.MjData(m)
    mujoco.mj_resetDataKeyframe(m, d, 0)
    d.qvel[3:6] = [0.3, -0.2, 0.5]
    mujoco.mj_forward(m, d)
    np.testing.assert_allclose(d.sensor("gyro").data, [0.3, -0.2, 0.5])
    np.testing.assert_allclose(d.sensor("body_quat").data, d.qpos[3:7])
    # At hover the accelerometer measures the specific force +g along body z.
    d.qvel[:] = 0.0
    mujoco.mj_forward(m, d)
    np.testing.assert_allclose(d.sensor("accelerometer").data, [0, 0, 9.81], atol=1e-9)


def test_world_pois_buildings_and_render_settings():
    path = [[0, 0, 2], [15, 0, 4], [25, 5, 5], [30, 20, 5]]
    m = build_world(POIS, keep_clear=[path], clearance=6.0, seed=5, markers=True)
    assert all(m.geom(poi_geom_name(n)).id >= 0 for n in POIS)
    with pytest.raises(KeyError):                       # markers are for the image checks only
        build_world(POIS, seed=5).geom(poi_geom_name("statue"))
    for name, p in POIS.items():
        g = m.geom(poi_geom_name(name))
        np.testing.assert_allclose(g.pos, p)
        assert g.size[0] == pytest.approx(0.5)
        np.testing.assert_allclose(m.mat_rgba[int(g.matid[0])][:3], [1, 0, 1])
    buildings = [m.geom(i) for i in range(m.ngeom) if (m.geom(i).name or "").startswith("building_")]
    assert len(buildings) >= 10
    seg = np.array(path, dtype=float)
    solid = [i for i in range(m.ngeom) if m.geom_bodyid[i] == 0 and m.geom_contype[i] and
             m.geom_type[i] != mujoco.mjtGeom.mjGEOM_PLANE and not m.geom(i).name.startswith(("subject_", "plinth_"))]
    assert len(solid) > 100                              # buildings, roofs, trees, benches, lamps
    d = mujoco.MjData(m)
    mujoco.mj_kinematics(m, d)
    for g in solid:
        # Every seeded object's centre is clearance + its bounding radius from the polyline (horizontally).
        c = d.geom_xpos[g][:2]
        dmin = min(np.linalg.norm(c - (a[:2] + np.clip((c - a[:2]) @ (e[:2] - a[:2]) / ((e[:2] - a[:2]) @ (e[:2] - a[:2])), 0, 1) * (e[:2] - a[:2])))
                   for a, e in zip(seg[:-1], seg[1:]))
        reach = math.hypot(*m.geom_size[g][:2]) if m.geom(g).name.startswith("building_") else 0.0
        assert dmin >= 6.0 + reach - 1e-6, m.geom(g).name
    assert m.vis.quality.shadowsize == 0 and m.vis.quality.offsamples == 0
    assert np.all(m.mat_reflectance == 0.0)
    mq = build_world(POIS, quality=True)
    assert mq.vis.quality.shadowsize == 4096 and mq.vis.quality.offsamples == 4
    assert mq.mat_reflectance[int(mq.geom("ground").matid[0])] > 0
    plain = build_world(POIS, seed=5, dressing=False)      # the test-pattern world of before
    assert plain.geom("ground").matid[0] == plain.mat("ground").id and plain.ngeom < m.ngeom
    # Seeded placement: same seed same world, another seed another one.
    # (the world's generated textures are pixel buffers, which MjSpec.to_xml cannot write: the
    # plain world's XML and the compiled models are compared)
    assert world_spec(POIS, seed=5, dressing=False).to_xml() == world_spec(POIS, seed=5, dressing=False).to_xml()
    assert world_spec(POIS, seed=5, dressing=False).to_xml() != world_spec(POIS, seed=6, dressing=False).to_xml()
    again = build_world(POIS, seed=5, keep_clear=[path], clearance=6.0, markers=True)
    for field in ("geom_pos", "geom_size", "geom_quat", "geom_matid", "tex_data", "mesh_vert"):
        assert np.array_equal(getattr(m, field), getattr(again, field)), field
    b5, b6 = build_world(POIS, seed=5), build_world(POIS, seed=6)
    assert np.array_equal(b5.geom_pos, build_world(POIS, seed=5).geom_pos)
    assert not np.array_equal(b5.geom_pos, b6.geom_pos)


def test_world_is_the_scene_file_edited_with_mjspec():
    """The world starts from models/scene.xml (vehicle included): the scene's textures, materials
    and sun are kept (the park adds its generated ones), its landmarks are gone, the ground is
    sized, and the added elements (buildings, subjects, POI markers, drag site and actuators) are
    there with their settings."""
    scene = mujoco.MjModel.from_xml_path(str(SCENE))
    m = build_world(POIS, ground_size=80.0, seed=2, markers=True)
    for name in SCENE_LANDMARKS:     # removed (the world's own building_0, building_1 are seeded)
        assert scene.geom(name).id >= 0
        assert name == "poi_marker" or not np.array_equal(m.geom(name).pos, scene.geom(name).pos)
    with pytest.raises(KeyError):
        m.geom("poi_marker")
    assert [scene.tex(i).name for i in range(scene.ntex)] == [m.tex(i).name for i in range(scene.ntex)]
    assert {m.tex(i).name for i in range(scene.ntex, m.ntex)} == {"grass", "gravel", "facade_a", "facade_b", "bark",
                                                                 "stone"}
    for i in range(scene.nmat):
        name = scene.mat(i).name
        if name != "ground":
            np.testing.assert_array_equal(m.mat(name).rgba, scene.mat(name).rgba)
    np.testing.assert_allclose(m.geom("ground").size[:2], [80.0, 80.0])
    assert m.geom("ground").matid[0] == m.mat("lawn").id
    np.testing.assert_allclose(m.mat("lawn").texrepeat, [40.0, 40.0])
    assert m.nbody == scene.nbody and m.body("bebop2").id == scene.body("bebop2").id
    assert [m.actuator(i).name for i in range(m.nu)] == ["thrust_fl", "thrust_fr", "thrust_rl", "thrust_rr",
                                                         "drag_x", "drag_y", "drag_z"]
    for i, name in enumerate(("drag_x", "drag_y", "drag_z")):
        a = m.actuator(name)
        assert m.actuator_trntype[a.id] == mujoco.mjtTrn.mjTRN_SITE
        assert m.actuator_trnid[a.id, 0] == m.site("imu").id and m.actuator_trnid[a.id, 1] == m.site("drag_ref").id
        np.testing.assert_array_equal(a.gear, np.eye(6)[i])
        assert m.actuator_biastype[a.id] == mujoco.mjtBias.mjBIAS_AFFINE and not m.actuator_ctrllimited[a.id]
    d = mujoco.MjData(m)
    mujoco.mj_kinematics(m, d)
    for name, p in POIS.items():
        # the subject's head is the POI, its feet on a plinth whose top is 1.62 m below it
        np.testing.assert_allclose(d.geom_xpos[m.geom(f"subject_{name}_head").id], p, atol=1e-9)
        plinth = m.geom(f"plinth_{name}")
        assert 2 * plinth.size[2] == pytest.approx(p[2] - 1.62) and plinth.contype == 1
    for i in range(5):   # buildings turned about z (a box mesh: turned in its own principal frame)
        R = d.geom_xmat[m.geom(f"building_{i}").id].reshape(3, 3)
        np.testing.assert_allclose(abs(R[2, 2]), 1.0, atol=1e-9)


def test_world_rejects_bad_poi():
    with pytest.raises(ValueError, match="POI 'x'"):
        build_world({"x": np.array([1.0, 2.0])})


def _renderer_or_skip(model, h, w):
    try:
        return mujoco.Renderer(model, h, w)
    except Exception as exc:  # no OpenGL context on this machine
        pytest.skip(f"off-screen rendering unavailable: {exc}")


def test_vehicle_never_enters_the_onboard_view():
    """Segmentation renders at the virtual gimbal's extremes (tilt -83..+17, pan +-35 deg): no
    pixel shows a vehicle geom (props, arms, pod, lens)."""
    m = build_world(seed=0, n_buildings=0)
    d = mujoco.MjData(m)
    mujoco.mj_resetDataKeyframe(m, d, 0)
    d.qpos[2] = 5.0
    cam = m.camera("onboard").id
    vehicle = {i for i in range(m.ngeom) if m.body_rootid[m.geom_bodyid[i]] == m.body("bebop2").id}
    r = _renderer_or_skip(m, 90, 160)
    r.enable_segmentation_rendering()
    try:
        for pan_deg, tilt_deg in [(0, 0), (35, 17), (-35, 17), (35, -83), (-35, -83), (0, -83), (0, 17)]:
            a, e = math.radians(pan_deg), math.radians(tilt_deg)
            q = np.zeros(4)
            mujoco.mju_mulQuat(q, np.array([math.cos(a / 2), 0, math.sin(a / 2), 0]),
                               np.array([math.cos(e / 2), math.sin(e / 2), 0, 0]))
            m.cam_quat[cam] = q
            mujoco.mj_forward(m, d)
            look = -d.cam_xmat[cam].reshape(3, 3)[:, 2]
            assert math.degrees(math.asin(look[2])) == pytest.approx(tilt_deg, abs=1e-9)
            r.update_scene(d, camera=cam)
            seg = r.render()
            ids = seg[..., 0][seg[..., 1] == int(mujoco.mjtObj.mjOBJ_GEOM)]
            seen = sorted({m.geom(int(i)).name for i in np.unique(ids) if int(i) in vehicle})
            assert seen == [], (pan_deg, tilt_deg)
            if tilt_deg < 0:
                assert np.any(ids == m.geom("ground").id)   # the render is real: the ground is seen
    finally:
        r.close()


def _scenario_worlds():
    from longtake.scenario import load_scenario

    out = {}
    for path in sorted((MODELS_DIR.parent / "scenarios").glob("*.yaml")):
        scn = load_scenario(path)
        out[f"world:{path.stem}"] = (scn.plan.pois, scn.seed)
    return out


SCENARIO_WORLDS = _scenario_worlds()


@pytest.mark.parametrize("name", ["bebop2.xml", "scene.xml", *SCENARIO_WORLDS])
def test_every_scene_steps_under_random_control_noise_without_warning(name):
    """The menagerie's model test: a few seconds under seeded random control noise (rotor thrusts
    about hover, anywhere in their range; drag actuators configured, random wind in their
    controls), no MuJoCo warning of any kind and a finite state at the end."""
    if name == "bebop2.xml":
        m = mujoco.MjModel.from_xml_path(str(BEBOP2))
    elif name == "scene.xml":
        m = mujoco.MjModel.from_xml_path(str(SCENE))
    else:
        pois, seed = SCENARIO_WORLDS[name]
        m = build_world(pois, seed=seed)
    d = mujoco.MjData(m)
    mujoco.mj_resetDataKeyframe(m, d, m.key("hover").id)
    thrust = [m.actuator(f"thrust_{r}").id for r in ("fl", "fr", "rl", "rr")]
    drag = [i for i in range(m.nu) if m.actuator(i).name.startswith("drag_")]
    assert len(drag) == (0 if name in ("bebop2.xml", "scene.xml") else 3)
    for i in drag:                                   # as Vehicle sets them: c = m lambda
        m.actuator_gainprm[i, 0] = 0.5 * 0.25
        m.actuator_biasprm[i, :3] = (0.0, 0.0, -0.5 * 0.25)
    lo, hi = m.actuator_ctrlrange[thrust].T
    hover = 0.5 * 9.81 / 4
    rng = np.random.default_rng(11)
    n_steps = int(round(3.0 / m.opt.timestep))
    top_speed = 0.0
    for k in range(n_steps):
        if k % 5 == 0:                               # a new command every control period
            d.ctrl[thrust] = np.clip(hover + 0.6 * rng.standard_normal(4), lo, hi)
            d.ctrl[drag] = 3.0 * rng.standard_normal(len(drag))
            top_speed = max(top_speed, float(np.linalg.norm(d.qvel[:3])))
        mujoco.mj_step(m, d)
    assert [w.number for w in d.warning] == [0] * len(d.warning), \
        {mujoco.mjtWarning(i).name: w.number for i, w in enumerate(d.warning) if w.number}
    assert np.all(np.isfinite(d.qpos)) and np.all(np.isfinite(d.qvel))
    assert d.time == pytest.approx(3.0)
    assert top_speed > 0.5                           # the noise really moved it (it may land: ground)
