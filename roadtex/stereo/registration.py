"""Registration of successive stereo point clouds into one road frame.

Successive pairs overlap by about half a field. Features tracked between their
left images give 3-D correspondences (each feature's 3-D position comes from
its own pair's dense reconstruction); a RANSAC rigid fit rejects mismatches and
the inliers are refitted rigidly (Kabsch/Umeyama without scale: a calibrated
rig is metric). Pair-to-pair transforms are chained as 4x4 matrices into
global poses. Chaining is a random walk, so the drift is reported against the
trailer's wheel odometry; a near-planar road constrains in-plane translation
only through the image features, which is why they, not ICP, drive the fit.
"""

from __future__ import annotations

import dataclasses

import numpy as np

# Points in a minimal rigid sample.
_RANSAC_MIN_SAMPLE = 3


def kabsch(src: np.ndarray, dst: np.ndarray, weights: np.ndarray | None = None) -> np.ndarray:
    """Rigid transform T (4x4) minimising sum w |T src - dst|^2 (no scale).

    Parameters
    ----------
    src, dst : ndarray, shape (N, 3)
    weights : ndarray, shape (N,), optional
    """
    src = np.asarray(src, dtype=np.float64)
    dst = np.asarray(dst, dtype=np.float64)
    if src.shape != dst.shape or src.ndim != 2 or src.shape[1] != 3 or src.shape[0] < _RANSAC_MIN_SAMPLE:
        raise ValueError(f"kabsch needs two matching (N >= 3, 3) arrays, got {src.shape} and {dst.shape}")
    w = np.ones(src.shape[0]) if weights is None else np.asarray(weights, dtype=np.float64)
    w = w / w.sum()
    cs, cd = w @ src, w @ dst
    h = (src - cs).T @ ((dst - cd) * w[:, None])
    u, _, vt = np.linalg.svd(h)
    # The sign fix keeps a proper rotation when the points are nearly coplanar (a road).
    s = np.diag([1.0, 1.0, np.sign(np.linalg.det(vt.T @ u.T))])
    r = vt.T @ s @ u.T
    t = np.eye(4)
    t[:3, :3] = r
    t[:3, 3] = cd - r @ cs
    return t


def apply(t: np.ndarray, points: np.ndarray) -> np.ndarray:
    """Apply a 4x4 rigid transform to (N, 3) points."""
    return points @ t[:3, :3].T + t[:3, 3]


def orthonormalise(t: np.ndarray) -> np.ndarray:
    """Nearest proper rotation in a 4x4 transform (chained products drift from SO(3))."""
    u, _, vt = np.linalg.svd(t[:3, :3])
    out = t.copy()
    out[:3, :3] = u @ np.diag([1.0, 1.0, np.linalg.det(u @ vt)]) @ vt
    return out


@dataclasses.dataclass
class RigidFit:
    transform: np.ndarray
    inliers: np.ndarray
    rms_m: float
    n_matches: int

    @property
    def n_inliers(self) -> int:
        return int(self.inliers.sum())


def ransac_rigid(src: np.ndarray, dst: np.ndarray, threshold_m: float, rng: np.random.Generator,
                 iterations: int = 500, min_inliers: int = 12) -> RigidFit:
    """Robust rigid fit dst ~ T src: RANSAC on minimal samples, then a rigid refit on the inliers.

    Raises
    ------
    ValueError
        With fewer than ``min_inliers`` inliers (the pair cannot be registered).
    """
    n = src.shape[0]
    if n < max(min_inliers, _RANSAC_MIN_SAMPLE):
        raise ValueError(f"only {n} feature correspondences; need at least {max(min_inliers, _RANSAC_MIN_SAMPLE)}")
    best = None
    for _ in range(iterations):
        idx = rng.choice(n, _RANSAC_MIN_SAMPLE, replace=False)
        # Nearly collinear samples give an ill-defined rotation: skip them.
        a, b, c = src[idx]
        if np.linalg.norm(np.cross(b - a, c - a)) < threshold_m**2:
            continue
        t = kabsch(src[idx], dst[idx])
        inl = np.linalg.norm(apply(t, src) - dst, axis=1) < threshold_m
        if best is None or inl.sum() > best.sum():
            best = inl
    if best is None or best.sum() < min_inliers:
        raise ValueError(f"rigid RANSAC found {0 if best is None else int(best.sum())} inliers of {n}; "
                         f"need at least {min_inliers}")
    # Refit on the inliers, then re-select once with the refined transform.
    t = kabsch(src[best], dst[best])
    inl = np.linalg.norm(apply(t, src) - dst, axis=1) < threshold_m
    t = kabsch(src[inl], dst[inl])
    res = np.linalg.norm(apply(t, src[inl]) - dst[inl], axis=1)
    return RigidFit(t, inl, float(np.sqrt(np.mean(res**2))), n)


def chain(relative: list[np.ndarray], first: np.ndarray | None = None) -> list[np.ndarray]:
    """Global poses from pair-to-pair transforms.

    ``relative[i]`` maps points of pair i+1 into the frame of pair i; the
    result maps each pair's points into the frame of pair 0 (or of ``first``).
    """
    poses = [np.eye(4) if first is None else first.copy()]
    for t in relative:
        poses.append(orthonormalise(poses[-1] @ t))
    return poses


def road_frame(points_cam0: np.ndarray, centres_cam0: np.ndarray, x0_m: float) -> np.ndarray:
    """Transform from the first pair's camera frame to a road frame.

    The road frame has z up along the normal of the road's best-fit plane, x
    along the direction of travel (the chained camera centres, projected on
    the plane) with x = ``x0_m`` under the first camera centre, and y to the
    left. The plane's height becomes z = 0.

    Parameters
    ----------
    points_cam0 : ndarray, shape (N, 3)
        Road points of the first pairs, in the first pair's camera frame.
    centres_cam0 : ndarray, shape (P, 3)
        Camera centres of all pairs in that frame (P >= 2).
    x0_m : float
        Along-track position of the first camera centre (from odometry).
    """
    c = points_cam0.mean(axis=0)
    _, _, vt = np.linalg.svd(points_cam0 - c, full_matrices=False)
    up = vt[2]
    # The cameras look down at the road, so "up" points from the road towards them.
    if np.dot(centres_cam0[0] - c, up) < 0:
        up = -up
    travel = centres_cam0[-1] - centres_cam0[0]
    ex = travel - np.dot(travel, up) * up
    if np.linalg.norm(ex) == 0:
        raise ValueError("camera centres do not move along the road: cannot define the travel direction")
    ex /= np.linalg.norm(ex)
    ey = np.cross(up, ex)
    r = np.vstack([ex, ey, up])  # rows: road axes in camera-0 coordinates
    foot = centres_cam0[0] - np.dot(centres_cam0[0] - c, up) * up
    t = np.eye(4)
    t[:3, :3] = r
    t[:3, 3] = -r @ foot + np.array([x0_m, 0.0, 0.0])
    return t


def refine_out_of_plane(src: np.ndarray, dst: np.ndarray, t: np.ndarray, max_distance_m: float,
                        iterations: int = 5, max_points: int = 20000,
                        rng: np.random.Generator | None = None,
                        max_slope_deg: float | None = None) -> tuple[np.ndarray, dict]:
    """Refine a rigid link's height and tilt by point-to-plane fitting of the dense overlap.

    Image features fix the in-plane motion well; the out-of-plane part (height,
    roll, pitch) is better constrained by the thousands of dense points the two
    clouds share. The road-normal axis is taken from ``dst``'s best-fit plane;
    only the translation along it and the rotations about the two in-plane axes
    are updated.

    Why only near-level points (``max_slope_deg``)
        The two clouds see their overlap from opposite ends of their fields,
        one looking forward, the other back. Where the surface is steep (sett
        flanks, arrises, joint walls) a correlation subset averages a relief
        that each view foreshortens differently, so the two clouds disagree
        there by an amount that grows with the view angle: a bias that pitches
        every link the same way and bends the chained road. On near-level
        points (sett tops) both views measure the same height.

    Parameters
    ----------
    src, dst : ndarray, shape (N, 3), (M, 3)
        Dense clouds; ``t`` maps ``src`` into ``dst``'s frame.
    max_distance_m : float
        Pairs of points farther apart than this are not used (outside the overlap).
    max_slope_deg : float, optional
        Use only ``dst`` points whose local surface (12 neighbours) is within
        this angle of the overlap's mean plane; all points when None.

    Returns
    -------
    transform : ndarray
        The refined transform (``t`` unchanged if refinement does not lower the residual).
    info : dict
        Points used and the rms point-to-plane residual before and after, in mm.
    """
    from scipy.spatial import cKDTree

    rng = rng or np.random.default_rng(0)
    tree = cKDTree(dst)
    c = dst.mean(axis=0)
    _, _, vt = np.linalg.svd(dst[rng.choice(dst.shape[0], min(dst.shape[0], 20000), replace=False)] - c,
                             full_matrices=False)
    e1, e2, n_axis = vt[0], vt[1], vt[2]
    # Local normals of dst from their 12 nearest neighbours, computed only where the
    # overlap needs them (the rest of dst is never paired) and kept for the iterations.
    normals = np.full(dst.shape, np.nan)

    def normals_at(idx):
        todo = np.unique(idx[np.isnan(normals[idx, 0])])
        if todo.size:
            _, nb = tree.query(dst[todo], k=12)
            pts = dst[nb] - dst[nb].mean(axis=1, keepdims=True)
            _, vec = np.linalg.eigh(np.einsum("nki,nkj->nij", pts, pts))
            normals[todo] = vec[:, :, 0] * np.sign(vec[:, :, 0] @ n_axis)[:, None]
        return normals[idx]

    d0, i0 = tree.query(apply(t, src), distance_upper_bound=max_distance_m)
    near = np.isfinite(d0)
    keep = np.zeros(src.shape[0], dtype=bool)
    keep[near] = True
    if max_slope_deg is not None:
        keep[near] = normals_at(i0[near]) @ n_axis >= np.cos(np.deg2rad(max_slope_deg))
    src = src[keep]
    if src.shape[0] > max_points:
        src = src[rng.choice(src.shape[0], max_points, replace=False)]

    def residual(tt):
        p = apply(tt, src)
        d, idx = tree.query(p, distance_upper_bound=max_distance_m)
        ok = np.isfinite(d)
        nrm = normals_at(idx[ok])
        r = np.einsum("ij,ij->i", p[ok] - dst[idx[ok]], nrm)
        return p[ok], r, nrm

    p, r, _ = residual(t)
    if r.size < 100:
        return t, {"points": int(r.size), "rms_before_mm": None, "rms_after_mm": None}
    before = float(np.sqrt(np.mean(r**2)))
    cur = t.copy()
    for _ in range(iterations):
        p, r, nrm = residual(cur)
        # Unknowns: rotation about e1 and e2 (through the overlap's centre) and shift along n_axis.
        q = p - c
        j = np.column_stack([np.einsum("ij,ij->i", np.cross(e1, q), nrm),
                             np.einsum("ij,ij->i", np.cross(e2, q), nrm),
                             nrm @ n_axis])
        step, *_ = np.linalg.lstsq(j, -r, rcond=None)
        a1, a2, dz = step
        rot = _axis_rotation(e1, a1) @ _axis_rotation(e2, a2)
        upd = np.eye(4)
        upd[:3, :3] = rot
        upd[:3, 3] = c - rot @ c + dz * n_axis
        cur = orthonormalise(upd @ cur)
    _, r_after, _ = residual(cur)
    after = float(np.sqrt(np.mean(r_after**2))) if r_after.size else np.inf
    info = {"points": int(r.size), "rms_before_mm": before * 1e3, "rms_after_mm": after * 1e3}
    return (cur, info) if after < before else (t, info)


def _axis_rotation(axis: np.ndarray, angle: float) -> np.ndarray:
    """Rotation by ``angle`` about a unit ``axis`` (Rodrigues)."""
    k = np.array([[0, -axis[2], axis[1]], [axis[2], 0, -axis[0]], [-axis[1], axis[0], 0]])
    return np.eye(3) + np.sin(angle) * k + (1 - np.cos(angle)) * k @ k
