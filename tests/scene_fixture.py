"""A small MuJoCo scene for the render, video and scoring tests (no dependency on models/).

A free body ``drone`` (FLU) with a child ``camera_mount`` rotated as in models/bebop2.xml, so that
the camera ``onboard`` (fovy 50 deg, mode fixed) looks along body +x at the identity cam_quat; a
textured ground; seeded random boxes for image texture; a magenta marker sphere ``poi_a``.
"""
from __future__ import annotations

import numpy as np

MARKER_POS = np.array([12.0, 3.0, 2.5])
MARKER_RADIUS = 0.5


def scene_xml(seed: int = 0, n_boxes: int = 40) -> str:
    rng = np.random.default_rng(seed)
    boxes = []
    for k in range(n_boxes):
        r = rng.uniform(15.0, 40.0)
        a = rng.uniform(-np.pi, np.pi)
        sx, sy, sz = rng.uniform(0.3, 1.5, size=3)
        c = rng.uniform(0.1, 0.9, size=3)
        c[1] = max(c[1], 0.5 * max(c[0], c[2]) + 0.1)  # keep boxes from looking magenta
        boxes.append(f'<geom type="box" pos="{r*np.cos(a):.3f} {r*np.sin(a):.3f} {sz:.3f}" '
                     f'size="{sx:.3f} {sy:.3f} {sz:.3f}" rgba="{c[0]:.2f} {c[1]:.2f} {c[2]:.2f} 1"/>')
    px, py, pz = MARKER_POS
    return f"""
<mujoco model="render_fixture">
  <visual><global offwidth="640" offheight="360"/><quality shadowsize="1024"/></visual>
  <asset>
    <texture name="ground" type="2d" builtin="checker" rgb1=".25 .35 .25" rgb2=".6 .6 .5"
             width="256" height="256" mark="random" random="0.15" markrgb=".9 .9 .9"/>
    <material name="ground" texture="ground" texrepeat="30 30" reflectance="0.2"/>
    <texture name="sky" type="skybox" builtin="gradient" rgb1=".5 .7 .9" rgb2=".1 .2 .4"
             width="64" height="64"/>
  </asset>
  <worldbody>
    <light pos="0 0 30" dir="0.3 0.2 -1" directional="true" castshadow="true"/>
    <geom name="ground" type="plane" size="60 60 .1" material="ground"/>
    {''.join(boxes)}
    <geom name="poi_a" type="sphere" size="{MARKER_RADIUS}" pos="{px} {py} {pz}" rgba="1 0 1 1"
          contype="0" conaffinity="0"/>
    <body name="drone" pos="0 0 2">
      <freejoint/>
      <geom type="box" size=".05 .05 .01" mass=".5" contype="0" conaffinity="0" group="3"/>
      <body name="camera_mount" pos="0.085 0 0" quat="0.5 0.5 -0.5 -0.5">
        <camera name="onboard" mode="fixed" fovy="50"/>
      </body>
    </body>
  </worldbody>
</mujoco>"""


def set_pose(model, data, pos, quat_wxyz) -> None:
    """Place the free body and update the kinematics and the camera poses (mj_camlight)."""
    import mujoco

    data.qpos[0:3] = pos
    data.qpos[3:7] = quat_wxyz
    mujoco.mj_kinematics(model, data)
    mujoco.mj_camlight(model, data)
