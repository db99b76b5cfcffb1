"""Inverse-distance interpolation of merged point clouds onto a regular road grid.

Each grid node takes the inverse-distance-weighted mean of the (at most ``k``)
nearest points within ``radius_m``; nodes with no point in that radius stay
NaN, so holes are visible and reported instead of being bridged by far-away
points. Point weights (a correlation quality) multiply the distance weights.
"""

from __future__ import annotations

import numpy as np
from scipy.spatial import cKDTree

from roadtex.surface.grid import RoadGrid


def idw_grid(points: np.ndarray, x: np.ndarray, y: np.ndarray, radius_m: float, k: int = 8, power: float = 2.0,
             weights: np.ndarray | None = None, workers: int = 1) -> tuple[np.ndarray, np.ndarray]:
    """Heights on the grid ``x[:, None], y[None, :]`` from scattered points.

    Parameters
    ----------
    points : ndarray, shape (N, 3)
        x, y, z in metres.
    x, y : ndarray
        Grid node coordinates.
    radius_m : float
        Largest distance a point may lie from a node to contribute.
    k : int
        Nearest points used per node.
    power : float
        Inverse-distance exponent.
    weights : ndarray, shape (N,), optional
        Extra per-point weights (e.g. correlation quality).
    workers : int
        Threads of the KD-tree query (-1 for all cores).

    Returns
    -------
    z : ndarray, shape (len(x), len(y))
        NaN where no point lies within ``radius_m``.
    count : ndarray of int
        Points that contributed to each node.
    """
    points = np.asarray(points, dtype=np.float64)
    if points.ndim != 2 or points.shape[1] != 3:
        raise ValueError(f"points must have shape (N, 3), got {points.shape}")
    if points.shape[0] == 0:
        return np.full((x.size, y.size), np.nan), np.zeros((x.size, y.size), dtype=np.int64)
    tree = cKDTree(points[:, :2])
    xx, yy = np.meshgrid(x, y, indexing="ij")
    d, idx = tree.query(np.column_stack([xx.ravel(), yy.ravel()]), k=k, distance_upper_bound=radius_m,
                        workers=workers)
    d = d.reshape(-1, k)
    idx = idx.reshape(-1, k)
    found = np.isfinite(d)
    safe = np.where(found, idx, 0)
    # A point exactly on a node would give an infinite weight: floor the distance at a
    # small fraction of the radius, which makes that point dominate as it should.
    w = np.where(found, 1.0 / np.maximum(d, 1e-3 * radius_m) ** power, 0.0)
    if weights is not None:
        w = w * np.where(found, np.asarray(weights, dtype=np.float64)[safe], 0.0)
    wsum = w.sum(axis=1)
    with np.errstate(invalid="ignore", divide="ignore"):
        z = (w * points[safe, 2]).sum(axis=1) / wsum
    z[wsum == 0] = np.nan
    return z.reshape(xx.shape), found.sum(axis=1).reshape(xx.shape)


def grid_from_points(points: np.ndarray, x0: float, x1: float, y0: float, y1: float, step_m: float,
                     radius_m: float, k: int = 8, power: float = 2.0, weights=None, meta: dict | None = None) -> RoadGrid:
    """A RoadGrid over ``[x0, x1] x [y0, y1]`` at ``step_m`` by :func:`idw_grid`."""
    nx = int(np.floor((x1 - x0) / step_m + 1e-9)) + 1
    ny = int(np.floor((y1 - y0) / step_m + 1e-9)) + 1
    x = x0 + step_m * np.arange(nx)
    y = y0 + step_m * np.arange(ny)
    z, count = idw_grid(points, x, y, radius_m, k, power, weights)
    return RoadGrid(z, step_m, step_m, x0, y0, None, dict(meta or {}))
