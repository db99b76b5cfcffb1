"""Figure of the stereo measurement accuracy: error histograms, PSD ratios, drift along the run."""

from __future__ import annotations

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402


def plot_measurement_accuracy(validations: list[dict], path) -> None:
    fig, axes = plt.subplots(1, 3, figsize=(14, 4.2), layout="constrained")
    for v in validations:
        h = v["error_histogram_mm"]
        centres = 0.5 * (np.asarray(h["edges"][1:]) + np.asarray(h["edges"][:-1]))
        counts = np.asarray(h["counts"], dtype=float)
        axes[0].plot(centres, counts / max(counts.sum(), 1), label=f"{v['section']}: rms on setts "
                     f"{v['stone_rms_error_mm']:.3f} mm")
        ratios = v["psd_ratio_octaves"]
        lo, hi = v["psd_band_m"]
        lam = np.geomspace(hi, lo, len(ratios) + 1)
        axes[1].semilogx(np.sqrt(lam[1:] * lam[:-1]) * 1e3, ratios, "o-", label=v["section"])
        d = v["drift_along_run"]
        axes[2].plot(d["x_m"], d["error_mm"], "o-", label=f"{v['section']}: {v['drift_end_mm']:.2f} mm at the end")
    axes[0].set_xlabel("height error after rigid alignment, mm")
    axes[0].set_ylabel("share of measured nodes")
    axes[0].set_title("height error (all measured nodes)")
    axes[1].axhspan(0.8, 1.2, color="g", alpha=0.1, label="target +-20 %")
    axes[1].set_xlabel("wavelength, mm")
    axes[1].set_ylabel("PSD measured / true (per octave)")
    axes[1].set_title("along-track PSD ratio")
    axes[2].axhline(validations[0]["targets"]["drift_end_mm"], color="r", ls="--", lw=0.8, label="target")
    axes[2].set_xlabel("x along the section, m")
    axes[2].set_ylabel("rig position error, mm")
    axes[2].set_title("registration drift")
    for ax in axes:
        ax.legend(fontsize=7)
    fig.savefig(path, dpi=110)
    plt.close(fig)
