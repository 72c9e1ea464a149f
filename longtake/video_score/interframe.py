"""The camera's motion between two frames, from the pixels: tracked corners, a robust homography,
and with the intrinsics the inter-frame rotation.

For every frame pair ``(k, k+1)``: Shi-Tomasi corners of frame k (``cv2.goodFeaturesToTrack``,
inside the mask if one is given) are tracked into frame k+1 by pyramidal Lucas-Kanade
(``cv2.calcOpticalFlowPyrLK``), kept when tracking them back lands within ``fb_max_px`` of where
they started, and a homography ``H`` (``u_{k+1} ~ H u_k``) is fitted by RANSAC
(``cv2.findHomography``, seeded, so a video always gives the same numbers) and refitted by least
squares on its inliers. A pair with fewer than ``min_inliers`` inliers has failed (no rates).

Rotation. A camera that only rotates maps directions as ``x_{k+1} = R x_k`` (OpenCV camera
frame: x right, y down, z forwards), so ``H = K R K^-1`` up to scale. ``R`` is fitted to the
homography's inliers directly, as directions ``b = K^-1 u / |K^-1 u|``: a RANSAC over pairs of
correspondences (two directions fix a rotation; seeded) keeps those within ``ransac_px / fx`` rad
of the best hypothesis, and Wahba's problem (``min sum |b1 - R b0|^2``, by SVD) is solved on
them. The rotation nearest to ``K^-1 H K`` would do under pure rotation too, but the 8-DOF
homography of corners bunched in a band of the image (a horizon, a ground) trades rotation for
its perspective terms: on the rendered panorama it gave pitch rates off by 3.5 deg/s RMS where
the 3-DOF fit is off by 0.04. A camera that also moves adds the parallax of its translation:
the error is of the order of the translation over the distance to the scene per frame
(:mod:`.parallax`; bench/results/image_rates.md).

With ``r = rotvec(R)`` (OpenCV camera frame) the camera's own rotation over the interval is
``Q = S R^T S`` in MuJoCo's camera frame (x right, y up, z backwards; ``S = diag(1, -1, -1)``),
``rotvec(Q) = (-r_x, r_y, r_z)``, and in this package's convention (``longtake.video_score``)
``yaw = r_y`` (left), ``pitch = -r_x`` (up), ``roll = -r_z`` (clockwise as the viewer sees it).

``tx_px, ty_px``: where ``H`` moves the principal point, minus the principal point [px] (image
x right, y down): the content's apparent motion at the image centre.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from longtake.video_score.intrinsics import Intrinsics

__all__ = ["TrackerSettings", "PairMotion", "InterFrameTracker", "rotation_from_homography",
           "homography_from_rotation", "angles_from_cv_rotation", "cv_rotation_from_angles",
           "plane_decompositions"]


@dataclass(frozen=True)
class TrackerSettings:
    """max_corners: corners per frame; quality: Shi-Tomasi quality level (fraction of the best);
    min_distance_px: spacing of the corners [px]; lk_window_px: Lucas-Kanade window [px];
    lk_levels: pyramid levels; fb_max_px: forward-backward tracking tolerance [px];
    ransac_px: RANSAC reprojection threshold [px]; min_inliers: inliers a pair needs;
    seed: RANSAC's random seed."""

    max_corners: int = 600
    quality: float = 0.005
    min_distance_px: float = 8.0
    lk_window_px: int = 21
    lk_levels: int = 3
    fb_max_px: float = 0.5
    ransac_px: float = 1.5
    min_inliers: int = 20
    seed: int = 0

    def __post_init__(self) -> None:
        if self.max_corners < 8 or self.min_inliers < 4 or self.lk_window_px < 5 or self.lk_levels < 0:
            raise ValueError(f"tracker settings out of range: {self!r}")
        if not (0 < self.quality < 1 and self.min_distance_px > 0 and self.fb_max_px > 0 and self.ransac_px > 0):
            raise ValueError(f"tracker settings out of range: {self!r}")

    def as_dict(self) -> dict:
        return {k: getattr(self, k) for k in self.__dataclass_fields__}


@dataclass(frozen=True)
class PairMotion:
    """The motion from one frame to the next.

    t0, t1: the frames' times [s]; angles: (yaw, pitch, roll) turned over the interval [rad]
    (NaN when failed); tx_px, ty_px: the principal point's image motion [px] (NaN when failed);
    inliers: RANSAC inliers; tracked: corners tracked; ok: enough inliers for a homography.
    planes: the homography's decompositions with the inliers in front of the camera, each
    ``(angles (3,), normal (3,), t_over_d (3,))`` (OpenCV camera frame; :mod:`.parallax`
    chooses one), empty when failed; plane_points: the homography's inliers ``(x0, x1)`` (n, 2)
    float32 [px] in the two frames (None when failed).
    """

    t0: float
    t1: float
    angles: np.ndarray
    tx_px: float
    ty_px: float
    inliers: int
    tracked: int
    ok: bool
    planes: tuple = ()
    plane_points: tuple | None = None

    @property
    def rates(self) -> np.ndarray:
        """(yaw, pitch, roll) rates [rad/s] over the interval."""
        return self.angles / (self.t1 - self.t0)


def rotation_from_homography(H: np.ndarray, K: np.ndarray) -> np.ndarray:
    """The rotation nearest to ``K^-1 H K`` (scaled to unit determinant), OpenCV camera frame."""
    M = np.linalg.solve(K, np.asarray(H, dtype=float)) @ K
    d = np.linalg.det(M)
    if not (math.isfinite(d) and d != 0):
        raise ValueError("singular homography")
    M = M / np.cbrt(d)
    U, _, Vt = np.linalg.svd(M)
    D = np.diag([1.0, 1.0, np.sign(np.linalg.det(U @ Vt))])
    return U @ D @ Vt


def homography_from_rotation(R_cv: np.ndarray, K: np.ndarray) -> np.ndarray:
    """``K R K^-1``: the image map of a pure rotation ``R`` (OpenCV camera frame)."""
    return K @ np.asarray(R_cv, dtype=float) @ np.linalg.inv(K)


def angles_from_cv_rotation(R_cv: np.ndarray) -> np.ndarray:
    """(yaw, pitch, roll) [rad] of the camera turning by the direction map ``R_cv`` (module docstring)."""
    from scipy.spatial.transform import Rotation

    r = Rotation.from_matrix(R_cv).as_rotvec()
    return np.array([r[1], -r[0], -r[2]])


def cv_rotation_from_angles(angles) -> np.ndarray:
    """The direction map ``R_cv`` of a camera turning by (yaw, pitch, roll) [rad] (the inverse of
    :func:`angles_from_cv_rotation`)."""
    from scipy.spatial.transform import Rotation

    yaw, pitch, roll = (float(a) for a in angles)
    return Rotation.from_rotvec([-pitch, yaw, -roll]).as_matrix()


def bearings(x: np.ndarray, K: np.ndarray) -> np.ndarray:
    """Unit directions (N, 3) of pixels ``x`` (N, 2) [px] in the OpenCV camera frame."""
    b = np.column_stack([x, np.ones(len(x))]) @ np.linalg.inv(K).T
    return b / np.linalg.norm(b, axis=1, keepdims=True)


def wahba_rotation(b0: np.ndarray, b1: np.ndarray) -> np.ndarray:
    """The rotation ``R`` minimising ``sum |b1_i - R b0_i|^2`` (Wahba's problem, by SVD; Markley
    1988): ``b0, b1`` (..., N, 3) unit directions, batched over leading axes."""
    B = np.swapaxes(b1, -1, -2) @ b0
    U, _, Vt = np.linalg.svd(B)
    d = np.sign(np.linalg.det(U @ Vt))
    D = np.zeros(B.shape)
    D[..., 0, 0] = 1.0
    D[..., 1, 1] = 1.0
    D[..., 2, 2] = d
    return U @ D @ Vt


def rotation_ransac(b0: np.ndarray, b1: np.ndarray, threshold_rad: float, rng: np.random.Generator,
                    hypotheses: int = 64) -> tuple[np.ndarray, np.ndarray]:
    """A rotation fitted robustly to direction pairs ``b0 -> b1`` (N, 3): hypotheses from random
    pairs of correspondences (two directions fix a rotation), the one with the most pairs within
    ``threshold_rad`` of their image kept and refitted on its inliers (twice). Returns (R, inliers)."""
    n = len(b0)
    i = rng.integers(n, size=hypotheses)
    j = (i + rng.integers(1, n, size=hypotheses)) % n           # a second, different correspondence
    idx = np.stack([i, j], axis=1)
    Rh = wahba_rotation(b0[idx], b1[idx])                        # (M, 3, 3)
    pred = np.matmul(b0[None], np.swapaxes(Rh, 1, 2))           # (M, N, 3): R b0 for each hypothesis
    err2 = np.sum((pred - b1[None]) ** 2, axis=2)               # chord^2 ~ angle^2 [rad^2]
    inl = err2 < threshold_rad ** 2
    best = inl[int(np.argmax(inl.sum(axis=1)))]
    R = wahba_rotation(b0[best], b1[best])
    for _ in range(2):
        best = np.linalg.norm(b0 @ R.T - b1, axis=1) < threshold_rad
        if best.sum() < 3:
            break
        R = wahba_rotation(b0[best], b1[best])
    return R, best


def plane_decompositions(H: np.ndarray, K: np.ndarray, x0: np.ndarray, x1: np.ndarray,
                         in_front: float = 0.8) -> tuple:
    """The decompositions ``H ~ K (R + t n^T / d) K^-1`` (Malis and Vargas 2007, through
    ``cv2.decomposeHomographyMat``) that keep most of the points ``x0 -> x1`` [px] in front of
    the camera: ``n^T b0 > 0`` and ``(R n)^T b1 > 0`` for at least ``in_front`` of them (the test of
    ``cv2.filterHomographyDecompByVisibleRefpoints``, which wants all: a few inliers off the
    plane, a tower above the horizon, would drop the true solution). Usually two, each
    ``(angles, n, t/d)`` with ``angles`` the (yaw, pitch, roll) of its ``R``."""
    import cv2

    try:
        _, Rs, ts, ns = cv2.decomposeHomographyMat(H, K)
    except cv2.error:
        return ()
    b0, b1 = bearings(x0, K), bearings(x1, K)
    out = []
    for R, t, n in zip(Rs, ts, ns):
        R, n = np.asarray(R), np.asarray(n).ravel()
        if np.mean(b0 @ n > 0) >= in_front and np.mean(b1 @ (R @ n) > 0) >= in_front:
            out.append((angles_from_cv_rotation(R), n, np.asarray(t).ravel()))
    return tuple(out)


class InterFrameTracker:
    """Frame-pair motion of a video fed one grayscale frame at a time.

    ``step(t, gray)`` returns the :class:`PairMotion` from the previous frame (None for the
    first); it keeps only the previous frame.

    Args:
        intrinsics: the camera (its size must be the frames').
        settings: the tracker's settings.
        mask: (H, W) bool/uint8, nonzero where corners may be taken (None: everywhere).
    """

    def __init__(self, intrinsics: Intrinsics, settings: TrackerSettings = TrackerSettings(), mask=None) -> None:
        import cv2

        self._cv2 = cv2
        self.intrinsics = intrinsics
        self.settings = settings
        self.K = intrinsics.K
        if mask is not None:
            m = np.asarray(mask)
            if m.shape != (intrinsics.height, intrinsics.width):
                raise ValueError(f"mask is {m.shape[1]} x {m.shape[0]} px, the frames "
                                 f"{intrinsics.width} x {intrinsics.height} px")
            mask = np.where(m != 0, 255, 0).astype(np.uint8)
        self.mask = mask
        self.reset()

    def reset(self) -> None:
        self._prev: tuple[float, np.ndarray] | None = None

    def step(self, t: float, gray: np.ndarray) -> PairMotion | None:
        gray = np.asarray(gray)
        if gray.shape != (self.intrinsics.height, self.intrinsics.width) or gray.dtype != np.uint8:
            raise ValueError(f"frame must be uint8 {self.intrinsics.height} x {self.intrinsics.width}, "
                             f"got {gray.dtype} {gray.shape}")
        prev, self._prev = self._prev, (float(t), gray)
        if prev is None:
            return None
        return self.pair(prev[0], prev[1], float(t), gray)

    def pair(self, t0: float, a: np.ndarray, t1: float, b: np.ndarray) -> PairMotion:
        """The motion from frame ``a`` (time t0) to frame ``b`` (t1)."""
        cv2, s = self._cv2, self.settings
        failed = PairMotion(t0, t1, np.full(3, np.nan), math.nan, math.nan, 0, 0, False)
        p0 = cv2.goodFeaturesToTrack(a, s.max_corners, s.quality, s.min_distance_px, mask=self.mask, blockSize=7)
        if p0 is None or len(p0) < s.min_inliers:
            return failed
        lk = dict(winSize=(s.lk_window_px, s.lk_window_px), maxLevel=s.lk_levels,
                  criteria=(cv2.TERM_CRITERIA_EPS | cv2.TERM_CRITERIA_COUNT, 30, 0.01))
        p1, st1, _ = cv2.calcOpticalFlowPyrLK(a, b, p0, None, **lk)
        pb, st2, _ = cv2.calcOpticalFlowPyrLK(b, a, p1, None, **lk)
        good = (st1[:, 0] == 1) & (st2[:, 0] == 1) & (np.linalg.norm((pb - p0)[:, 0], axis=1) < s.fb_max_px)
        n = int(np.count_nonzero(good))
        if n < s.min_inliers:
            return PairMotion(t0, t1, np.full(3, np.nan), math.nan, math.nan, 0, n, False)
        x0, x1 = p0[good, 0].astype(np.float64), p1[good, 0].astype(np.float64)
        cv2.setRNGSeed(s.seed)
        H, inl = cv2.findHomography(x0, x1, cv2.RANSAC, s.ransac_px, maxIters=2000, confidence=0.999)
        if H is None:
            return PairMotion(t0, t1, np.full(3, np.nan), math.nan, math.nan, 0, n, False)
        inl = inl[:, 0].astype(bool)
        ni = int(np.count_nonzero(inl))
        if ni < s.min_inliers:
            return PairMotion(t0, t1, np.full(3, np.nan), math.nan, math.nan, ni, n, False)
        H2, _ = cv2.findHomography(x0[inl], x1[inl], 0)  # least squares on the inliers
        if H2 is not None:
            H = H2
        b0, b1 = bearings(x0, self.K), bearings(x1, self.K)
        R, rin = rotation_ransac(b0, b1, s.ransac_px / self.intrinsics.fx, np.random.default_rng(s.seed))
        ni = int(np.count_nonzero(rin))
        if ni < s.min_inliers:
            return PairMotion(t0, t1, np.full(3, np.nan), math.nan, math.nan, ni, n, False)
        c = np.array([self.intrinsics.cx, self.intrinsics.cy, 1.0])
        hc = H @ c
        return PairMotion(t0, t1, angles_from_cv_rotation(R), float(hc[0] / hc[2] - c[0]),
                          float(hc[1] / hc[2] - c[1]), ni, n, True,
                          plane_decompositions(H, self.K, x0[inl], x1[inl]),
                          (x0[inl].astype(np.float32), x1[inl].astype(np.float32)))
