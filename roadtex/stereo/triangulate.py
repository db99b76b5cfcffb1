"""3-D points from the disparities of a rectified pair.

Frames (OpenCV's ``stereoRectify`` conventions)
    ``Q`` (4 x 4) maps a rectified left-image point and its disparity to
    homogeneous coordinates in the *rectified* left camera frame:
    ``[X, Y, Z, W] = Q @ [x, y, d, 1]``, point ``(X, Y, Z) / W`` in the units
    of the calibration's translation (metres here). For a rig whose principal
    points were made equal by rectification, ``Z = f b / d``.
    ``R1`` rotates the unrectified left camera frame into the rectified one
    (both share the optical centre), so ``X_cam = R1.T @ X_rect``.

Depth noise
    Differentiating ``Z = f b / d`` gives ``sigma_Z = Z**2 / (f b) * sigma_d``.
    With subset correlation (``sigma_d`` about 0.02 px) at Z = 0.5 m,
    f = 1600 px and b = 0.1 m that is 0.03 mm; SGBM's 0.17 px gives 0.27 mm.
"""

from __future__ import annotations

import numpy as np

from roadtex.stereo.correlate import Disparity

#: Disparity fields that can be passed through as the per-point quality.
QUALITY_FIELDS = ("zncc", "disparity_std_px", "texture", "misfit")


def depth_noise_m(z_m, f_px: float, baseline_m: float, disparity_noise_px):
    """Standard deviation of depth caused by disparity noise.

    Parameters
    ----------
    z_m : float or ndarray
        Depth, m.
    f_px : float
        Rectified focal length, px.
    baseline_m : float
        Stereo baseline, m.
    disparity_noise_px : float or ndarray
        Disparity standard deviation, px.

    Returns
    -------
    float or ndarray
        ``z**2 / (f b) * sigma_d``, m (first-order propagation of ``Z = f b / d``).
    """
    if f_px <= 0 or baseline_m <= 0:
        raise ValueError(f"focal length and baseline must be positive, got {f_px} px and {baseline_m} m")
    return np.asarray(z_m, dtype=np.float64) ** 2 / (f_px * baseline_m) * disparity_noise_px


def focal_baseline(Q: np.ndarray) -> tuple[float, float]:
    """Rectified focal length (px) and baseline (m) held in a ``stereoRectify`` Q matrix.

    ``Q[2, 3]`` is the focal length and ``Q[3, 2] = -1 / Tx`` with ``Tx`` the
    rectified x-translation of the right camera (negative for a right camera
    to the right of the left one), so the baseline is ``1 / |Q[3, 2]|``.
    """
    q = _check_q(Q)
    if q[3, 2] == 0:
        raise ValueError("Q[3, 2] is zero: not a stereo reprojection matrix")
    return float(q[2, 3]), float(1.0 / abs(q[3, 2]))


def _check_q(Q) -> np.ndarray:
    q = np.asarray(Q, dtype=np.float64)
    if q.shape != (4, 4) or not np.isfinite(q).all():
        raise ValueError(f"Q must be a finite 4 x 4 matrix, got shape {q.shape}")
    return q


def reproject(x_px, y_px, disparity_px, Q: np.ndarray) -> np.ndarray:
    """Points ``(X, Y, Z) / W`` with ``[X, Y, Z, W] = Q @ [x, y, d, 1]``, shape (N, 3).

    Rows with a non-finite disparity or ``W <= 0`` (a point at or behind
    infinity) come out as NaN.
    """
    q = _check_q(Q)
    x = np.asarray(x_px, dtype=np.float64).ravel()
    y = np.asarray(y_px, dtype=np.float64).ravel()
    d = np.asarray(disparity_px, dtype=np.float64).ravel()
    if not x.shape == y.shape == d.shape:
        raise ValueError(f"x, y and disparity need one length, got {x.shape}, {y.shape}, {d.shape}")
    hom = np.stack([x, y, d, np.ones_like(d)])
    out = q @ hom
    w = out[3]
    with np.errstate(divide="ignore", invalid="ignore"):
        pts = (out[:3] / w).T
    pts[~(np.isfinite(d) & (w > 0))] = np.nan
    return pts


def disparity_to_points(disp: Disparity, Q: np.ndarray, quality: str = "zncc") -> tuple[np.ndarray, np.ndarray]:
    """Valid disparities as 3-D points in the rectified left camera frame.

    Parameters
    ----------
    disp : Disparity
        Result of :func:`roadtex.stereo.correlate.correlate`.
    Q : ndarray, shape (4, 4)
        Reprojection matrix of ``cv2.stereoRectify`` (translation in metres).
    quality : str
        Which per-point field to return alongside (one of :data:`QUALITY_FIELDS`).

    Returns
    -------
    points : ndarray, shape (N, 3)
        Metres, one row per valid sample, in the order of
        ``disp.x_px[disp.valid]``.
    quality : ndarray, shape (N,)
        The chosen field at the same samples.
    """
    if quality not in QUALITY_FIELDS:
        raise ValueError(f"quality must be one of {QUALITY_FIELDS}, got {quality!r}")
    valid = np.asarray(disp.valid, dtype=bool)
    pts = reproject(disp.x_px[valid], disp.y_px[valid], disp.disparity_px[valid], Q)
    return pts, np.asarray(getattr(disp, quality), dtype=np.float64)[valid]


def depth_std_m(disp: Disparity, Q: np.ndarray) -> np.ndarray:
    """Predicted depth standard deviation of the valid samples, m (order of ``disparity_to_points``)."""
    f_px, baseline_m = focal_baseline(Q)
    valid = np.asarray(disp.valid, dtype=bool)
    z = reproject(disp.x_px[valid], disp.y_px[valid], disp.disparity_px[valid], Q)[:, 2]
    return depth_noise_m(z, f_px, baseline_m, disp.disparity_std_px[valid])


def to_left_camera(points: np.ndarray, R1: np.ndarray) -> np.ndarray:
    """Rotate points from the rectified left frame back to the unrectified left camera frame.

    Parameters
    ----------
    points : ndarray, shape (N, 3)
    R1 : ndarray, shape (3, 3)
        Rectification rotation of the left camera from ``cv2.stereoRectify``
        (unrectified -> rectified).

    Returns
    -------
    ndarray, shape (N, 3)
        ``R1.T @ X`` for every row ``X``.
    """
    pts = np.asarray(points, dtype=np.float64)
    r = np.asarray(R1, dtype=np.float64)
    if pts.ndim != 2 or pts.shape[1] != 3:
        raise ValueError(f"points must be N x 3, got {pts.shape}")
    if r.shape != (3, 3):
        raise ValueError(f"R1 must be 3 x 3, got {r.shape}")
    # Row vectors: (R1.T @ X).T = X.T @ R1.
    return pts @ r
