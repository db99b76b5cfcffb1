"""Filling holes (NaN) in a road grid, for exports whose readers cannot take NaN."""

from __future__ import annotations

import numpy as np


def _fill_axis(z: np.ndarray) -> np.ndarray:
    """Linear interpolation along axis 0, column by column; ends take the nearest value."""
    out = z.copy()
    idx = np.arange(z.shape[0])
    for j in range(z.shape[1]):
        col = out[:, j]
        bad = np.isnan(col)
        if bad.any() and not bad.all():
            col[bad] = np.interp(idx[bad], idx[~bad], col[~bad])
    return out


def fill_holes(z: np.ndarray, copy: bool = True) -> tuple[np.ndarray, int]:
    """Fill NaN cells, first along the track, then across it.

    Along-track interpolation comes first because a lane of a scan is one
    continuous measurement; whole lanes without data are then filled from
    their lateral neighbours.

    Parameters
    ----------
    z : ndarray, shape (nx, ny)
    copy : bool, optional
        False: a grid without holes is returned as it is, not copied (for callers that only
        read the result; a copy of a 100 m road at 1 mm is 400 MB). Default True.

    Returns
    -------
    filled : ndarray
        Copy of ``z`` without NaN (``z`` itself with ``copy=False`` and no holes).
    n_filled : int
        Number of cells that were NaN.

    Raises
    ------
    ValueError
        If ``z`` holds no finite value.
    """
    z = np.asarray(z, dtype=np.float64)
    n = int(np.isnan(z).sum())
    if n == 0:
        return (z.copy() if copy else z), 0
    if n == z.size:
        raise ValueError("cannot fill holes: the grid holds no valid height")
    out = _fill_axis(z)
    if np.isnan(out).any():
        out = _fill_axis(out.T).T
    return out, n
