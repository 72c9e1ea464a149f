"""Off-screen renders of the onboard camera, and the clock that says when a video frame is due.

MuJoCo renders off screen through EGL (``MUJOCO_GL=egl``) or OSMesa (``MUJOCO_GL=osmesa``). MuJoCo's
own ``mujoco.Renderer`` reads the variable once, when ``mujoco`` is first imported;
:class:`OnboardRenderer` makes its GL context itself (MuJoCo's EGL/OSMesa wrappers, then
``MjrContext``/``mjr_render``), so it does not depend on the import order. :func:`ensure_gl_backend`
still runs at the import of this module and sets ``MUJOCO_GL`` when unset.

On a CPU (Mesa's software rasteriser) shadows, reflections and multisampling cost about ten times
the frame time (docs/design.md: ~4 fps against ~40 fps at 640 x 360), so they are off by default and
``quality=True`` turns them on.

The loop shape (frames on the simulation clock, rendering overlapped with encoding)::

    clock = FrameClock(fps, control_dt)
    renderer = OnboardRenderer(model, "onboard", 640, 360)
    with VideoWriter(out / "onboard.mp4", fps, 640, 360) as video:
        for k in range(n_steps):                       # control step k at t = k * control_dt
            ...                                        # control, then mj_step(s)
            res = gimbal.apply(data, heading_ref, elevation_ref)   # every step: log res
            if clock.is_due(k):
                video.write(renderer.render(data))
"""
from __future__ import annotations

import ctypes
import math
import os
from fractions import Fraction

from ..errors import LongtakeError

__all__ = [
    "RenderBackendError",
    "ensure_gl_backend",
    "OnboardRenderer",
    "FrameClock",
]

_BACKENDS = {
    # MUJOCO_GL value: (shared libraries to try, Debian/Ubuntu package that provides them)
    "egl": (("libEGL.so.1", "libEGL.so"), "libegl1 (and libgl1-mesa-dri for the software renderer)"),
    "osmesa": (("libOSMesa.so.8", "libOSMesa.so.6", "libOSMesa.so"), "libosmesa6"),
}


class RenderBackendError(LongtakeError, RuntimeError):
    """No usable off-screen OpenGL backend; the message names the system package to install."""


def _loadable(names: tuple[str, ...]) -> bool:
    for name in names:
        try:
            ctypes.CDLL(name)
            return True
        except OSError:
            continue
    return False


def _missing_message() -> str:
    return ("no off-screen OpenGL backend for MuJoCo: install the system package "
            f"{_BACKENDS['egl'][1]} for MUJOCO_GL=egl, or {_BACKENDS['osmesa'][1]} for "
            "MUJOCO_GL=osmesa (e.g. `apt-get install libegl1 libgl1-mesa-dri` or "
            "`apt-get install libosmesa6`)")


def ensure_gl_backend(preferred: str = "egl") -> str:
    """Choose the off-screen OpenGL backend, 'egl' or 'osmesa', and return its name.

    ``MUJOCO_GL`` (or ``PYOPENGL_PLATFORM``) set to one of them by the user wins. Otherwise
    ``preferred`` is used when its library loads, else the other one, and ``MUJOCO_GL`` is set to
    it (when unset) so that code importing ``mujoco`` later agrees. :class:`OnboardRenderer`
    creates its GL context itself, so it works even when ``mujoco`` was imported first.

    Raises:
        RenderBackendError: the chosen or every library fails to load; the message names the
            system package to install.
    """
    for var in ("MUJOCO_GL", "PYOPENGL_PLATFORM"):
        chosen = os.environ.get(var, "").strip().lower()
        if chosen in _BACKENDS:
            if not _loadable(_BACKENDS[chosen][0]):
                raise RenderBackendError(f"{var}={chosen} but its library cannot be loaded: "
                                         f"install the system package {_BACKENDS[chosen][1]}")
            return chosen
    order = [preferred] + [b for b in _BACKENDS if b != preferred]
    for backend in order:
        if backend in _BACKENDS and _loadable(_BACKENDS[backend][0]):
            if not os.environ.get("MUJOCO_GL"):
                os.environ["MUJOCO_GL"] = backend
            return backend
    raise RenderBackendError(_missing_message())


def _gl_context(backend: str, width: int, height: int):
    """A current off-screen GL context of MuJoCo's EGL or OSMesa wrapper."""
    try:
        if backend == "egl":
            from mujoco.egl import GLContext
        else:
            from mujoco.osmesa import GLContext
        ctx = GLContext(width, height)
        ctx.make_current()
        return ctx
    except Exception as err:  # ImportError, OSError, RuntimeError, OpenGL's GLError ...
        other = "osmesa" if backend == "egl" else "egl"
        raise RenderBackendError(
            f"cannot create an off-screen OpenGL context with {backend} ({err}); install the "
            f"system package {_BACKENDS[backend][1]}, or run with MUJOCO_GL={other} (package "
            f"{_BACKENDS[other][1]}) in a fresh process") from err


try:  # before `import mujoco` where possible, so that mujoco's own renderer agrees
    ensure_gl_backend()
except RenderBackendError:  # raised again, clearly, when a renderer is made
    pass

import mujoco  # noqa: E402
import numpy as np  # noqa: E402

from .errors import RateError  # noqa: E402


class OnboardRenderer:
    """Renders one camera of a model off screen, RGB uint8 (height, width, 3).

    Args:
        model: the MuJoCo model. Its off-screen buffer size (set to the image size) and
            multisampling are set for the GL context and restored afterwards, so the caller's
            model is left as it was.
        camera: the camera's name (or id).
        width, height: image size [px] (default 640 x 360).
        quality: False (default): shadows, reflections and multisampling off, fast on a CPU;
            True: MuJoCo's defaults (shadows, reflections, 4x multisampling; a 2048 shadow map
            when the model has none). Which lights cast shadows and how reflective materials
            are stays the model's (``light castshadow``, ``material reflectance``).

    Raises:
        RenderBackendError: no GL context can be created (names the missing system package).
        ValueError: unknown camera, or a non-positive size.
    """

    def __init__(self, model: mujoco.MjModel, camera: str | int = "onboard", width: int = 640,
                 height: int = 360, quality: bool = False) -> None:
        if int(width) <= 0 or int(height) <= 0:
            raise ValueError(f"image size must be positive, got {width} x {height} px")
        if isinstance(camera, str):
            cam_id = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_CAMERA, camera)
            if cam_id < 0:
                raise ValueError(f"the model has no camera named {camera!r}")
        else:
            cam_id = int(camera)
            if not 0 <= cam_id < model.ncam:
                raise ValueError(f"camera id {cam_id} out of range [0, {model.ncam})")
        self.model = model
        self.camera_id = int(cam_id)
        self.width = int(width)
        self.height = int(height)
        self.quality = bool(quality)
        backend = ensure_gl_backend()
        g, q = model.vis.global_, model.vis.quality
        saved = (g.offwidth, g.offheight, q.offsamples, q.shadowsize)
        # an off-screen buffer of exactly the image size: a larger one (e.g. 1920 x 1080 in the
        # world model) is cleared on every frame for nothing
        g.offwidth, g.offheight = self.width, self.height
        q.offsamples = max(q.offsamples, 4) if self.quality else 0
        if self.quality and q.shadowsize <= 0:
            q.shadowsize = 2048   # the shadow map is allocated with the context
        self._gl = None
        self._ctx = None
        try:
            self._gl = _gl_context(backend, g.offwidth, g.offheight)
            self._ctx = mujoco.MjrContext(model, mujoco.mjtFontScale.mjFONTSCALE_100)
            mujoco.mjr_setBuffer(mujoco.mjtFramebuffer.mjFB_OFFSCREEN, self._ctx)
        except BaseException:
            self.close()
            raise
        finally:
            g.offwidth, g.offheight, q.offsamples, q.shadowsize = saved
        self.backend = backend
        self._scene = mujoco.MjvScene(model, maxgeom=10000)
        self._scene.flags[mujoco.mjtRndFlag.mjRND_SHADOW] = self.quality
        self._scene.flags[mujoco.mjtRndFlag.mjRND_REFLECTION] = self.quality
        self._rect = mujoco.MjrRect(0, 0, self.width, self.height)
        self._camera = mujoco.MjvCamera()
        self._camera.type = mujoco.mjtCamera.mjCAMERA_FIXED
        self._camera.fixedcamid = self.camera_id
        self.scene_option = mujoco.MjvOption()
        self._buffer = np.empty((self.height, self.width, 3), np.uint8)

    @property
    def scene(self) -> mujoco.MjvScene:
        """The MuJoCo scene (its ``flags`` hold the shadow/reflection settings)."""
        return self._scene

    @property
    def fovy(self) -> float:
        """Vertical field of view of the camera [rad]."""
        return math.radians(float(self.model.cam_fovy[self.camera_id]))

    @property
    def focal_px(self) -> float:
        """Pinhole focal length [px]: (height / 2) / tan(fovy / 2); pixels are square."""
        return 0.5 * self.height / math.tan(0.5 * self.fovy)

    def render(self, data: mujoco.MjData, out: np.ndarray | None = None) -> np.ndarray:
        """Render the camera as seen in ``data``'s current kinematics; (height, width, 3) uint8.

        The camera pose is ``data.cam_xpos/cam_xmat`` (set by ``mj_forward``/``mj_camlight``,
        which :meth:`~longtake.sim.gimbal.VirtualGimbal.apply` calls). Row 0 is the top of the
        image. ``out``, if given, is filled and returned; otherwise a new array is returned.
        """
        if self._ctx is None:
            raise RuntimeError("OnboardRenderer.render called after close()")
        self._gl.make_current()
        mujoco.mjv_updateScene(self.model, data, self.scene_option, None, self._camera,
                               mujoco.mjtCatBit.mjCAT_ALL, self._scene)
        mujoco.mjr_render(self._rect, self._scene, self._ctx)
        mujoco.mjr_readPixels(self._buffer, None, self._rect, self._ctx)
        if out is None:
            return self._buffer[::-1].copy()   # OpenGL's rows go bottom-up
        np.copyto(out, self._buffer[::-1])
        return out

    def close(self) -> None:
        """Free the GL resources (idempotent)."""
        ctx, gl = getattr(self, "_ctx", None), getattr(self, "_gl", None)
        if ctx is not None:
            if gl is not None:
                gl.make_current()
            ctx.free()
        if gl is not None:
            gl.free()
        self._ctx = None
        self._gl = None

    def __enter__(self) -> "OnboardRenderer":
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def __del__(self) -> None:
        try:
            self.close()
        except Exception:
            pass


def _as_fraction(x: float, max_denominator: int) -> Fraction:
    return Fraction(x).limit_denominator(max_denominator)


class FrameClock:
    """On which control steps a video frame is due (frames on the simulation clock).

    Frame ``i`` belongs at time ``i / fps``; it is taken on the control step nearest to it,
    ``k_i = floor(i * r + 1/2)`` with ``r = 1 / (fps * control_dt)`` control steps per frame,
    computed in exact rational arithmetic (no drift over long flights). The capture time is then
    off the nominal frame time by at most ``control_dt / 2`` (zero when ``r`` is a whole number).

    Args:
        fps: video frame rate [1/s] (e.g. 30).
        control_dt: control step T_S [s] (frames are taken between control steps).
        strict: require ``1 / fps`` to be a whole multiple of ``control_dt`` (no jitter).

    Raises:
        RateError: non-positive or non-finite rates; a control step longer than a frame period
            (frames would be skipped); with ``strict``, a frame period that is not a whole multiple
            of the control step.
    """

    def __init__(self, fps: float, control_dt: float, strict: bool = False) -> None:
        if not (math.isfinite(fps) and fps > 0 and math.isfinite(control_dt) and control_dt > 0):
            raise RateError(f"frame rate and control step must be positive and finite, got "
                            f"fps={fps!r}, control_dt={control_dt!r} s")
        self.fps = float(fps)
        self.control_dt = float(control_dt)
        self._r = 1 / (_as_fraction(fps, 1001000) * _as_fraction(control_dt, 10**9))
        if self._r < 1:
            raise RateError(f"control step {control_dt!r} s is longer than the frame period "
                            f"1/{fps!r} s: frames would be skipped; use a control step of at most "
                            f"{1.0 / fps!r} s or a lower frame rate")
        if strict and self._r.denominator != 1:
            raise RateError(f"frame period 1/{fps!r} s is not a whole multiple of the control step "
                            f"{control_dt!r} s ({float(self._r):.6g} steps per frame); choose "
                            f"control_dt = 1/(k * {fps!r}) s or pass strict=False")

    @property
    def steps_per_frame(self) -> float:
        """Control steps per video frame (may be fractional)."""
        return float(self._r)

    @property
    def max_jitter_s(self) -> float:
        """Largest gap between a frame's capture time and its nominal time [s]."""
        return 0.0 if self._r.denominator == 1 else 0.5 * self.control_dt

    def frame_step(self, i: int) -> int:
        """Control step on which frame ``i`` is taken."""
        return math.floor(i * self._r + Fraction(1, 2))

    def frame_index(self, step: int) -> int | None:
        """Index of the frame due on control step ``step``, or None when none is due."""
        if step < 0:
            return None
        i = math.ceil((step - Fraction(1, 2)) / self._r)
        i = max(i, 0)
        return i if self.frame_step(i) == step else None

    def is_due(self, step: int) -> bool:
        """True when a frame is due on control step ``step`` (step 0 is t = 0)."""
        return self.frame_index(step) is not None

    def n_frames(self, n_steps: int) -> int:
        """Number of frames due on control steps 0 .. n_steps - 1."""
        if n_steps <= 0:
            return 0
        # frames i >= 0 with frame_step(i) <= n_steps - 1, i.e. i * r + 1/2 < n_steps
        return math.ceil((n_steps - Fraction(1, 2)) / self._r)
