"""Figure of one road: height map, the centre-lane profile and the PSD against ISO 8608 bands."""

from __future__ import annotations

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402

import warnings  # noqa: E402

from roadtex.surface import iso8608  # noqa: E402
from roadtex.surface import chunks  # noqa: E402
from roadtex.surface.grid import RoadGrid  # noqa: E402

#: Largest height map drawn, in cells along and across the track: about twice the map
#: panel's pixels at the figure's size and dpi. Larger grids are block-averaged to it, so a
#: 100 m road at 1 mm (5e7 cells) is drawn from 1.2e6 and never copied whole.
MAP_CELLS = (2400, 600)

#: Length-to-width ratio beyond which the map is drawn stretched across the track: at true
#: aspect a long narrow road would be a few pixels high.
MAX_EQUAL_ASPECT = 20.0


def block_mean_map(z: np.ndarray, max_cells: tuple[int, int] = MAP_CELLS) -> tuple[np.ndarray, int, int]:
    """Block means (NaN ignored) of ``z`` on blocks of ``kx x ky`` cells, with ``kx, ky`` the
    smallest integers that bring the map within ``max_cells``.

    Returns the map and ``(kx, ky)``; cells left over at the far ends (fewer than one block)
    are dropped. Works strip by strip, so the full grid is never copied.
    """
    nx, ny = z.shape
    kx, ky = -(-nx // max_cells[0]), -(-ny // max_cells[1])
    if kx == 1 and ky == 1:
        return np.asarray(z, dtype=float), 1, 1
    nxo, nyo = nx // kx, ny // ky
    out = np.empty((nxo, nyo))
    with warnings.catch_warnings():
        # a block entirely in a hole is NaN in the picture too
        warnings.simplefilter("ignore", RuntimeWarning)
        for strip in chunks.column_blocks(kx * ny, nxo):
            s, e = strip.start, strip.stop
            blk = z[s * kx : e * kx, : nyo * ky].reshape(e - s, kx, nyo, ky)
            out[s:e] = np.nanmean(blk, axis=(1, 3))
    return out, kx, ky


def plot_road(grid: RoadGrid, psd: pd.DataFrame, metrics: dict, path) -> dict:
    """Write a three-panel PNG for one road grid.

    Returns how the map was drawn: ``map_block_cells`` (cells averaged per picture cell along
    and across the track) and ``map_stretched`` (drawn with y stretched, for a long road).
    """
    fig = plt.figure(figsize=(11, 7.5), layout="constrained")
    gs = fig.add_gridspec(2, 2, height_ratios=[1.0, 1.1])
    ax_map = fig.add_subplot(gs[0, :])
    ax_prof = fig.add_subplot(gs[1, 0])
    ax_psd = fig.add_subplot(gs[1, 1])

    zmap, kx, ky = block_mean_map(grid.z)
    ref = np.nanmedian(zmap)
    zmap_mm = (zmap - ref) * 1e3
    lo, hi = np.nanpercentile(zmap_mm, [1, 99])
    x_end = grid.x[zmap.shape[0] * kx - 1]
    y_end = grid.y[zmap.shape[1] * ky - 1]
    extent = [grid.x[0], x_end, grid.y[0], y_end]
    long_road = (x_end - grid.x[0]) > MAX_EQUAL_ASPECT * max(y_end - grid.y[0], grid.dy)
    im = ax_map.imshow(zmap_mm.T, origin="lower", extent=extent, aspect="auto" if long_road else "equal",
                       cmap="terrain", vmin=lo, vmax=hi, interpolation="nearest")
    fig.colorbar(im, ax=ax_map, label="height about median, mm", shrink=0.8)
    ax_map.set_xlabel("x along track, m")
    ax_map.set_ylabel("y, m")
    drawn = "" if kx == ky == 1 else f"; drawn as means of {kx} x {ky} cells"
    stretched = "; y stretched" if long_road else ""
    ax_map.set_title(f"{metrics['section']} at {metrics['dx_mm']:g} mm "
                     f"({metrics['subsample_method']}), {100 * metrics['missing_fraction']:.2f} % missing"
                     f"{drawn}{stretched}")

    j = grid.shape[1] // 2
    ax_prof.plot(grid.x, (grid.z[:, j] - ref) * 1e3, lw=0.7)
    ax_prof.set_xlabel("x along track, m")
    ax_prof.set_ylabel("height, mm")
    ax_prof.set_title(f"centre lane (y = {grid.y[j]:.3f} m)")

    n = psd["n_cpm"].to_numpy()
    ax_psd.loglog(n, psd["gd_m3"].to_numpy(), lw=1.0, color="k", label="road (lane average)")
    nn = np.geomspace(min(n.min(), 0.011), n.max(), 50)
    for letter, (low, _) in iso8608.CLASS_BOUNDS_M3.items():
        if low > 0:
            ax_psd.loglog(nn, iso8608.iso_psd(nn, low), lw=0.5, color="0.6")
            # Boundary lines are labelled by the class above them, inside the axes.
            ax_psd.text(nn[-1], iso8608.iso_psd(nn[-1], low), f" {letter}", fontsize=7, color="0.4",
                        va="bottom", ha="right", clip_on=True)
    if metrics["gd0_m3"] is not None:
        band = metrics["iso_band_cpm"]
        ax_psd.loglog(nn, iso8608.iso_psd(nn, metrics["gd0_m3"]), "r--", lw=1,
                      label=f"fit: Gd(n0) = {metrics['gd0_m3']:.3g} m³, class {metrics['iso_class']}")
        ax_psd.axvspan(band[0], band[1], color="r", alpha=0.06, label="fitting band")
    else:
        ax_psd.text(0.02, 0.95, "too short for an ISO 8608 fit", transform=ax_psd.transAxes, fontsize=8, va="top")
    ax_psd.set_xlabel("spatial frequency n, cycles/m")
    ax_psd.set_ylabel("Gd(n), m³")
    ax_psd.set_xlim(nn[0], nn[-1])
    ax_psd.set_ylim(np.nanmin(psd["gd_m3"]) / 3, np.nanmax(psd["gd_m3"]) * 30)
    ax_psd.legend(fontsize=7, loc="lower left")
    ax_psd.set_title("displacement PSD with ISO 8608 class boundaries")
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return {"map_block_cells": (kx, ky), "map_stretched": bool(long_road)}
