"""Accuracy of a processed road grid against the generated campaign's true surface."""

from __future__ import annotations

import numpy as np

from roadtex.surface.grid import RoadGrid

# Nodes of two grids coincide when their positions agree to this fraction of a step.
_NODE_RTOL = 1e-6


def compare_road(measured: RoadGrid, truth: RoadGrid) -> dict:
    """Height errors of ``measured`` on the nodes it shares with ``truth``.

    Both grids must have the same steps; offsets may differ by whole steps.
    """
    if abs(measured.dx - truth.dx) > _NODE_RTOL * truth.dx or abs(measured.dy - truth.dy) > _NODE_RTOL * truth.dy:
        raise ValueError(f"grids differ in step: measured {measured.dx, measured.dy}, truth {truth.dx, truth.dy}")
    ox = (measured.x0 - truth.x0) / truth.dx
    oy = (measured.y0 - truth.y0) / truth.dy
    if abs(ox - round(ox)) > 1e-3 or abs(oy - round(oy)) > 1e-3:
        raise ValueError("grid nodes do not coincide with the truth's nodes")
    ox, oy = int(round(ox)), int(round(oy))
    i0, j0 = max(0, ox), max(0, oy)
    i1 = min(truth.shape[0], ox + measured.shape[0])
    j1 = min(truth.shape[1], oy + measured.shape[1])
    t = truth.z[i0:i1, j0:j1]
    m = measured.z[i0 - ox:i1 - ox, j0 - oy:j1 - oy]
    ok = np.isfinite(t) & np.isfinite(m)
    err = m[ok] - t[ok]
    return {
        "n_compared": int(ok.sum()),
        "missing_fraction": float(1 - ok.mean()),
        "bias_mm": float(err.mean() * 1e3),
        "rms_error_mm": float(np.sqrt(np.mean(err**2)) * 1e3),
        "max_abs_error_mm": float(np.abs(err).max() * 1e3),
        "p99_abs_error_mm": float(np.percentile(np.abs(err), 99) * 1e3),
    }
