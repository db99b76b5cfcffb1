"""The macro diagnosis's evidence figure: where the residual was, what the extension took away."""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path

import numpy as np

from roadtex.diagnosis.vehicle_cases import vehicle_case


def macro_figure(report: Mapping, measured: list, baseline: tuple, extended: tuple, comparison: Mapping,
                 path) -> Path:
    """Three panels: held-out Eq. 22 error per channel before and after the accepted causes; the
    held-out residual rms per segment on the profile channel before and after; the profile channel
    of one held-out repeat against the baseline and the re-simulated extended model."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    channels = list(report["channels"])
    fig, axes = plt.subplots(3, 1, figsize=(9, 10), constrained_layout=True)
    ax = axes[0]
    before = [report["channels"][c]["error_before_pct"] for c in channels]
    after = [report["channels"][c]["error_after_pct"] for c in channels]
    pos = np.arange(len(channels))
    ax.bar(pos - 0.2, before, 0.4, label="baseline")
    ax.bar(pos + 0.2, after, 0.4, label="with the accepted causes (linearised)")
    for k, c in enumerate(channels):
        names = ", ".join(v["name"] for v in report["channels"][c]["accepted"]) or "none"
        ax.text(k, max(before[k], after[k]), names, ha="center", va="bottom", fontsize=7, rotation=0, wrap=True)
    ax.set_xticks(pos, channels)
    ax.set_ylabel("held-out Eq. 22 error, %")
    ax.set_title("Macro diagnosis: held-out error per channel and the causes accepted")
    ax.legend(fontsize=8)

    profile = report.get("profile_channel") or channels[0]
    seg = report["channels"][profile]["residual_by_segment"]
    ax = axes[1]
    labels = [k for k in seg["before"]]
    pos = np.arange(len(labels))
    ax.bar(pos - 0.2, [seg["before"][k] for k in labels], 0.4, label="baseline")
    ax.bar(pos + 0.2, [seg["after"].get(k, np.nan) for k in labels], 0.4, label="with the accepted causes")
    ax.set_xticks(pos, labels, fontsize=8)
    ax.set_ylabel(f"held-out residual rms of {profile}")
    ax.set_title("Where the residual is, by segment")
    ax.legend(fontsize=8)

    ax = axes[2]
    held = [(s, m) for s, m in measured if int(m["repeat"]) > int(report["training_repeats"])]
    series, meta = held[0]
    kw = dict(step_m=float(comparison["step_mm"]) * 1e-3, max_shift_m=float(comparison["max_shift_mm"]) * 1e-3,
              exclude_start_m=float(comparison["exclude_start_m"]))
    base = vehicle_case("baseline", series, meta, baseline[0], baseline[1], profile, training=False, **kw)
    ext = vehicle_case("extended", series, meta, extended[0], extended[1], profile, training=False, **kw)
    ax.plot(base.meta["distance_m"], base.measured, "k-", lw=0.8,
            label=f"measured (repeat {meta['repeat']}, held out)")
    ax.plot(base.meta["distance_m"], base.predicted, "-", lw=0.8, label=f"baseline ({base.error_pct():.2f} %)")
    ax.plot(ext.meta["distance_m"], ext.predicted, "-", lw=0.8,
            label=f"extended, re-simulated ({ext.error_pct():.2f} %)")
    for s in baseline[1]["segments"]:
        ax.axvline(float(s["x_start_m"]), color="0.7", lw=0.5)
        ax.text(0.5 * (float(s["x_start_m"]) + float(s["x_end_m"])), ax.get_ylim()[1], s["name"], ha="center",
                va="top", fontsize=7)
    ax.set_xlabel("distance along the section, m")
    ax.set_ylabel(profile)
    ax.legend(fontsize=8, loc="best")
    fig.suptitle("Figure: macro diagnosis (results/diagnosis/macro.json)", fontsize=9)
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return path
