"""Figure of one road: height map, the centre-lane profile and the PSD against ISO 8608 bands."""

from __future__ import annotations

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402

from roadtex.surface import iso8608  # noqa: E402
from roadtex.surface.grid import RoadGrid  # noqa: E402


def plot_road(grid: RoadGrid, psd: pd.DataFrame, metrics: dict, path) -> None:
    """Write a three-panel PNG for one road grid."""
    fig = plt.figure(figsize=(11, 7.5), layout="constrained")
    gs = fig.add_gridspec(2, 2, height_ratios=[1.0, 1.1])
    ax_map = fig.add_subplot(gs[0, :])
    ax_prof = fig.add_subplot(gs[1, 0])
    ax_psd = fig.add_subplot(gs[1, 1])

    z_mm = (grid.z - np.nanmedian(grid.z)) * 1e3
    lo, hi = np.nanpercentile(z_mm, [1, 99])
    extent = [grid.x[0], grid.x[-1], grid.y[0], grid.y[-1]]
    im = ax_map.imshow(z_mm.T, origin="lower", extent=extent, aspect="equal", cmap="terrain", vmin=lo, vmax=hi,
                       interpolation="nearest")
    fig.colorbar(im, ax=ax_map, label="height about median, mm", shrink=0.8)
    ax_map.set_xlabel("x along track, m")
    ax_map.set_ylabel("y, m")
    ax_map.set_title(f"{metrics['section']} at {metrics['dx_mm']:g} mm "
                     f"({metrics['subsample_method']}), {100 * metrics['missing_fraction']:.2f} % missing")

    j = grid.shape[1] // 2
    ax_prof.plot(grid.x, z_mm[:, j], lw=0.7)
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
