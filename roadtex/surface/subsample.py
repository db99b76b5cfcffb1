"""Subsampling a fine road grid to a coarser resolution.

Two methods, because they answer different questions:

- ``decimate`` keeps every k-th node, as a coarser instrument that samples
  points would. It aliases stone edges and joints into the coarse grid.
- ``block_average`` averages k x k blocks, as an instrument with a footprint
  of the coarse cell would. It low-passes the texture instead of aliasing it.

Tables record which method produced a road.
"""

from __future__ import annotations

import numpy as np

from roadtex.surface.grid import RoadGrid

METHODS = ("decimate", "block_average")
# Relative tolerance for "the target step is an integer multiple of the source step".
_STEP_RTOL = 1e-6


def subsample_factor(step_m: float, target_m: float) -> int:
    """Integer factor k with ``k * step == target``; raises ValueError otherwise."""
    k = int(round(target_m / step_m))
    if k < 1 or abs(k * step_m - target_m) > _STEP_RTOL * target_m:
        raise ValueError(
            f"target step {target_m * 1e3:g} mm is not an integer multiple of the grid step {step_m * 1e3:g} mm"
        )
    return k


def subsample(grid: RoadGrid, target_m: float, method: str = "block_average", min_valid_fraction: float = 0.5) -> RoadGrid:
    """Subsample a grid to ``target_m`` in both directions.

    Parameters
    ----------
    grid : RoadGrid
        Source grid.
    target_m : float
        New step in metres along and across the track; must be an integer
        multiple of both source steps.
    method : {"decimate", "block_average"}
    min_valid_fraction : float
        ``block_average`` only: a block with fewer valid cells than this
        fraction becomes a hole (NaN) rather than the mean of a few cells.

    Returns
    -------
    RoadGrid
        For ``block_average`` the node of a block is its centre, so ``x0`` and
        ``y0`` move by ``(k - 1) / 2`` source steps.
    """
    if method not in METHODS:
        raise ValueError(f"unknown subsampling method {method!r}; expected one of {METHODS}")
    kx = subsample_factor(grid.dx, target_m)
    ky = subsample_factor(grid.dy, target_m)
    meta = {**grid.meta, "subsample_method": method, "subsample_factor": [kx, ky],
            "source_dx_m": grid.dx, "source_dy_m": grid.dy}
    if method == "decimate":
        return RoadGrid(grid.z[::kx, ::ky].copy(), grid.dx * kx, grid.dy * ky, grid.x0, grid.y0,
                        grid.modelled[::kx, ::ky].copy(), meta)
    nx, ny = grid.z.shape[0] // kx, grid.z.shape[1] // ky
    if nx < 2 or ny < 2:
        raise ValueError(f"grid {grid.z.shape} is too small to block-average by {kx} x {ky}")
    blocks = grid.z[: nx * kx, : ny * ky].reshape(nx, kx, ny, ky)
    valid = np.isfinite(blocks)
    count = valid.sum(axis=(1, 3))
    total = np.where(valid, blocks, 0.0).sum(axis=(1, 3))
    with np.errstate(invalid="ignore", divide="ignore"):
        z = total / count
    z[count < min_valid_fraction * kx * ky] = np.nan
    modelled = grid.modelled[: nx * kx, : ny * ky].reshape(nx, kx, ny, ky).mean(axis=(1, 3)) > 0.5
    return RoadGrid(z, grid.dx * kx, grid.dy * ky, grid.x0 + 0.5 * (kx - 1) * grid.dx,
                    grid.y0 + 0.5 * (ky - 1) * grid.dy, modelled, meta)
