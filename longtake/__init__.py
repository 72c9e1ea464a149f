"""longtake: a MuJoCo testbed for autonomous aerial long takes."""
import os as _os

# MuJoCo reads MUJOCO_GL once, when it is first imported: default to off-screen EGL before any
# submodule imports it (a user's explicit setting wins).
_os.environ.setdefault("MUJOCO_GL", "egl")

__version__ = "0.1.0"
