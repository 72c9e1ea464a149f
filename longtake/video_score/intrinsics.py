"""The pinhole camera a video is measured with.

Pixel coordinates follow OpenCV: ``(u, v)`` from the top-left corner of the image, u to the right
and v down, pixel centres at integers; ``K = [[fx, 0, cx], [0, fy, cy], [0, 0, 1]]`` maps a
direction ``(x, y, z)`` of the camera frame (x right, y down, z forwards) to ``(u, v, 1) ~ K (x, y,
z)``. No lens distortion is modelled: a video from a real lens should be undistorted first, or
its rates carry the distortion's error near the edges.

``--hfov-deg D`` assumes square pixels and the principal point at the image centre:
``fx = fy = (W/2) / tan(D/2)``, ``cx = (W-1)/2``, ``cy = (H-1)/2``. A file gives ``fx, fy, cx,
cy`` (JSON or YAML, optionally the ``width``/``height`` they were calibrated at, which must then
match the video).
"""
from __future__ import annotations

import json
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from longtake.errors import LongtakeError

__all__ = ["Intrinsics", "intrinsics_from_file"]


@dataclass(frozen=True)
class Intrinsics:
    """A pinhole camera: focal lengths fx, fy [px], principal point cx, cy [px] (OpenCV pixel
    convention, module docstring), image width and height [px]."""

    fx: float
    fy: float
    cx: float
    cy: float
    width: int
    height: int

    def __post_init__(self) -> None:
        for name in ("fx", "fy", "cx", "cy"):
            v = getattr(self, name)
            if not (isinstance(v, (int, float)) and math.isfinite(v)):
                raise ValueError(f"Intrinsics.{name} must be a finite number, got {v!r}")
        if not (self.fx > 0 and self.fy > 0):
            raise ValueError(f"focal lengths must be positive, got fx={self.fx!r}, fy={self.fy!r}")
        if not (int(self.width) == self.width > 0 and int(self.height) == self.height > 0):
            raise ValueError(f"image size must be positive integers, got {self.width!r} x {self.height!r}")

    @classmethod
    def from_hfov(cls, hfov: float, width: int, height: int) -> "Intrinsics":
        """Square pixels, centred principal point, horizontal field of view ``hfov`` [rad]."""
        if not (math.isfinite(hfov) and 0 < hfov < math.pi):
            raise ValueError(f"horizontal field of view must be in (0, pi) rad, got {hfov!r}")
        f = 0.5 * width / math.tan(0.5 * hfov)
        return cls(f, f, 0.5 * (width - 1), 0.5 * (height - 1), int(width), int(height))

    @classmethod
    def from_vfov(cls, vfov: float, width: int, height: int) -> "Intrinsics":
        """Square pixels, centred principal point, vertical field of view ``vfov`` [rad] (MuJoCo's
        ``fovy``: its renderer uses ``f = (H/2) / tan(fovy/2)``)."""
        if not (math.isfinite(vfov) and 0 < vfov < math.pi):
            raise ValueError(f"vertical field of view must be in (0, pi) rad, got {vfov!r}")
        f = 0.5 * height / math.tan(0.5 * vfov)
        return cls(f, f, 0.5 * (width - 1), 0.5 * (height - 1), int(width), int(height))

    @property
    def K(self) -> np.ndarray:
        """The 3 x 3 camera matrix."""
        return np.array([[self.fx, 0.0, self.cx], [0.0, self.fy, self.cy], [0.0, 0.0, 1.0]])

    @property
    def hfov(self) -> float:
        """Horizontal field of view [rad] (centred principal point assumed)."""
        return 2.0 * math.atan(0.5 * self.width / self.fx)

    def scaled(self, width: int, height: int) -> "Intrinsics":
        """The same camera at another resolution (the frames resized, not cropped)."""
        sx, sy = width / self.width, height / self.height
        return Intrinsics(self.fx * sx, self.fy * sy, (self.cx + 0.5) * sx - 0.5, (self.cy + 0.5) * sy - 0.5,
                          int(width), int(height))


def intrinsics_from_file(path: str | Path, width: int, height: int) -> Intrinsics:
    """Intrinsics from a JSON or YAML file with ``fx, fy, cx, cy`` [px] (and optionally
    ``width, height`` [px], which must equal the video's).

    Raises:
        LongtakeError: the file cannot be read, a field is missing or not a positive number, or the
            calibrated size is not the video's.
    """
    path = Path(path)
    try:
        text = path.read_text()
    except OSError as e:
        raise LongtakeError(f"cannot read the intrinsics file: {e.strerror or e}", file=str(path)) from None
    try:
        if path.suffix.lower() == ".json":
            doc = json.loads(text)
        else:
            import yaml

            doc = yaml.safe_load(text)
    except Exception as e:  # json.JSONDecodeError, yaml.YAMLError
        raise LongtakeError(f"not a JSON or YAML mapping ({type(e).__name__}); expected fx, fy, cx, cy in px",
                            file=str(path)) from None
    if not isinstance(doc, dict):
        raise LongtakeError("expected a mapping with fx, fy, cx, cy in px", file=str(path))
    vals = {}
    for name in ("fx", "fy", "cx", "cy"):
        v = doc.get(name)
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
            raise LongtakeError(f"expected a finite number of pixels, got {v!r}", file=str(path), field=name)
        vals[name] = float(v)
    for name in ("fx", "fy"):
        if vals[name] <= 0:
            raise LongtakeError(f"expected a positive focal length in px, got {vals[name]!r}", file=str(path),
                                field=name)
    for name, actual in (("width", width), ("height", height)):
        if name in doc and doc[name] != actual:
            raise LongtakeError(f"calibrated at {doc[name]!r} px but the video's {name} is {actual} px",
                                file=str(path), field=name)
    return Intrinsics(vals["fx"], vals["fy"], vals["cx"], vals["cy"], int(width), int(height))
