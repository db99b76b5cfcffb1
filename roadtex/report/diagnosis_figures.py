"""The diagnosis's evidence figures: where the residual was, which candidates gained, what the extension took away."""

from __future__ import annotations

import math
import textwrap
from collections.abc import Mapping, Sequence
from pathlib import Path

import numpy as np
import pandas as pd

from roadtex.diagnosis.vehicle_cases import vehicle_case


def macro_figure(report: Mapping, measured: list, baseline: tuple, extended: tuple, comparison: Mapping,
                 path) -> Path:
    """Four panels: held-out Eq. 22 error per channel before and after the accepted causes; the
    held-out residual rms per segment on the profile channel before and after; the profile channel
    of one held-out repeat against the baseline and the re-simulated extended model; every
    candidate's held-out gain on the profile channel round by round (:func:`verdict_panel`)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    channels = list(report["channels"])
    fig, axes = plt.subplots(4, 1, figsize=(9, 13.5), constrained_layout=True,
                             gridspec_kw={"height_ratios": [1, 1, 1.2, 1]})
    ax = axes[0]
    before = [report["channels"][c]["error_before_pct"] for c in channels]
    after = [report["channels"][c]["error_after_pct"] for c in channels]
    pos = np.arange(len(channels))
    ax.bar(pos - 0.2, before, 0.4, label="baseline")
    ax.bar(pos + 0.2, after, 0.4, label="with the accepted causes (linearised)")
    for k, c in enumerate(channels):
        # Upright, one cause per line: side by side, neighbouring channels' lists would run into each other.
        names = "\n".join(v["name"] for v in report["channels"][c]["accepted"]) or "none"
        ax.text(k, max(before[k], after[k]), names, ha="center", va="bottom", fontsize=6, rotation=90,
                linespacing=1.1)
    ax.set_xticks(pos, channels)
    # Room above the tallest bar for its causes (upright: about 30 characters tall).
    top = np.nanmax(np.r_[before, after]) if np.isfinite(np.r_[before, after]).any() else 1.0
    ax.set_ylim(0, top * 2.3)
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
    verdict_panel(axes[3], report["channels"][profile]["rounds"], report["channels"][profile]["accepted"],
                  f"Candidates on {profile}, round by round")
    fig.suptitle("Figure: macro diagnosis (results/diagnosis/macro.json)", fontsize=9)
    return _save(fig, path)


def _save(fig, path) -> Path:
    import matplotlib.pyplot as plt

    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return path


def _finite(value) -> bool:
    return value is not None and math.isfinite(value)


def verdict_panel(ax, rounds: Sequence[Mapping], accepted: Sequence[Mapping], title: str) -> None:
    """Every candidate's held-out gain (Eq. 22 points) with two standard errors, one row per
    candidate and round: the one accepted in each round in green (the baseline re-fit too, when
    mis-calibration explained the round best), the baseline re-fit (the bar a named cause must beat)
    hatched, passing but not chosen in light green, the rest grey. An unfitted candidate has no
    bar and says so. A red diamond marks the candidate's reach (``reach_pct``: the most its
    credible range moves the held-out error); a candidate the runs cannot show is labelled
    "not observable"."""
    chosen = {(int(v["round"]), v["name"]) for v in accepted}
    y = np.arange(len(rounds))[::-1]
    for yy, v in zip(y, rounds):
        reach = v.get("reach_pct")
        if _finite(reach):
            ax.plot([reach], [yy], marker="D", color="tab:red", ms=3.5, ls="none", gid="reach")
        gain, se = v.get("mean_gain_pct"), v.get("gain_se_pct")
        if (int(v["round"]), v["name"]) in chosen:
            colour = "tab:green"
        elif v.get("passed"):
            colour = "#b7e4b7"
        else:
            colour = "0.6"
        if _finite(gain):
            ax.barh(yy, gain, xerr=2 * se if _finite(se) else None, color=colour,
                    hatch="//" if v.get("baseline") else None, edgecolor="0.3", lw=0.4, capsize=2)
        else:
            ax.text(0, yy, " not scored", va="center", fontsize=6, color="0.4")
    names = [f"r{v['round']} {v['name']}" + (" (baseline re-fit)" if v.get("baseline") else "")
             + (" (not observable)" if v.get("observable") is False else "") for v in rounds]
    ax.set_yticks(y, names, fontsize=6)
    ax.axvline(0, color="0.3", lw=0.6)
    ax.set_xlabel("held-out gain, Eq. 22 points (bar: mean, whisker: 2 standard errors, red diamond: reach)")
    found = ", ".join(f"round {v['round']}: {v['name']}" for v in accepted) or "none"
    ax.set_title(textwrap.fill(f"{title} (accepted: {found})", 110), fontsize=9)
    ax.grid(axis="x", alpha=0.3)


def micro_figure(report: Mapping, extended: pd.DataFrame, path) -> Path:
    """Three panels: every candidate's held-out gain per round; each held-out case's Eq. 22 error
    before and after the accepted causes; the friction along the drag line of the held-out case the
    extension helped most, measured against the baseline and the extended estimate."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    cases = [c for c in report["cases"] if not c["training"]
             and _finite(c["error_before_pct"]) and _finite(c["error_after_pct"])]
    if not cases:
        raise ValueError("the micro diagnosis report has no held-out case with finite errors to show")
    fig, axes = plt.subplots(3, 1, figsize=(9, 12.5), constrained_layout=True,
                             gridspec_kw={"height_ratios": [1.3, 1, 1]})
    names = ", ".join(v["name"] for v in report["accepted"]) or "none"
    verdict_panel(axes[0], report["rounds"], report["accepted"], "Candidates on the friction coefficient, round by round")

    ax = axes[1]
    cases = sorted(cases, key=lambda c: (c["surface"], c["displacement_mm"], c["speed_m_min"]))
    pos = np.arange(len(cases))
    ax.bar(pos - 0.2, [c["error_before_pct"] for c in cases], 0.4, label="baseline estimate")
    ax.bar(pos + 0.2, [c["error_after_pct"] for c in cases], 0.4, label=f"extended ({names})")
    # one line per case, upright: thirty drag runs side by side stay readable
    ax.set_xticks(pos, [f"{c['surface']} {c['displacement_mm']:g} mm {c['speed_m_min']:g} m/min" for c in cases],
                  fontsize=6, rotation=90)
    ax.set_ylabel("held-out Eq. 22 error, %")
    ax.set_title(f"Held-out cases: {report['error_before_pct']:.1f} % before, "
                 f"{report['error_after_pct']:.1f} % after (means)", fontsize=9)
    ax.legend(fontsize=8)

    ax = axes[2]
    best = max(cases, key=lambda c: c["error_before_pct"] - c["error_after_pct"])
    sel = extended[(extended["surface"] == best["surface"]) & (extended["displacement_mm"] == best["displacement_mm"])
                   & (extended["speed_m_min"] == best["speed_m_min"])]
    if sel.empty:
        raise ValueError(f"the extended estimates have no rows for held-out case {best['case']}")
    x = sel["x_m"].to_numpy() * 1e3
    ax.plot(x, sel["mu_measured"], "k-", lw=0.8, label="measured (drag test)")
    ax.plot(x, sel["mu_baseline"], "-", lw=0.9, label=f"baseline estimate ({best['error_before_pct']:.1f} %)")
    ax.plot(x, sel["mu_extended"], "-", lw=0.9, label=f"extended estimate ({best['error_after_pct']:.1f} %)")
    ax.set_xlabel("position along the drag line, mm")
    ax.set_ylabel("friction coefficient")
    which = "the case the extension helped most" if report["accepted"] else "no cause accepted: extended = baseline"
    ax.set_title(f"Held-out {best['surface']}, {best['displacement_mm']:g} mm, {best['speed_m_min']:g} m/min "
                 f"({which})", fontsize=9)
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3)
    fig.suptitle("Figure: micro diagnosis (results/diagnosis/micro.json)", fontsize=9)
    return _save(fig, path)


def _spans(labels, region):
    """(start, end) index runs where ``labels == region``."""
    inside = np.asarray([lab == region for lab in labels])
    edges = np.flatnonzero(np.diff(np.r_[False, inside, False].astype(int)))
    return list(zip(edges[::2], edges[1::2] - 1))


def causes_figure(causes: Sequence[tuple[str, Mapping]], path, title: str) -> Path:
    """One panel per accepted cause: the held-out residual it met and what it explains of it, on
    the held-out case it helped most, its region shaded, its gain and signature in the title.

    ``causes`` pairs a label (the channel, or ``""``) with an accepted verdict carrying
    ``evidence`` (:func:`roadtex.diagnosis.engine.cause_evidence`). With none, one panel says so.
    """

    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    n = max(1, len(causes))
    fig, axes = plt.subplots(n, 1, figsize=(9, 2.9 * n + 0.6), constrained_layout=True, squeeze=False)
    if not causes:
        ax = axes[0, 0]
        ax.text(0.5, 0.5, "No cause passed: the held-out gains of every candidate stayed within the noise\n"
                "floor or below the baseline re-fit (see the candidates figure and table).",
                ha="center", va="center", fontsize=9)
        ax.set_axis_off()
    for ax, (label, v) in zip(axes[:, 0], causes):
        ev = v.get("evidence") or {}
        gain = f"{v['mean_gain_pct']:.3g}" if _finite(v.get("mean_gain_pct")) else "n/a"
        se = f"{v['gain_se_pct']:.2g}" if _finite(v.get("gain_se_pct")) else "n/a"
        head = f"{label + ': ' if label else ''}round {v['round']} {v['name']}: held-out gain {gain} +- {se} points"
        if not ev:
            ax.text(0.5, 0.5, "no held-out evidence recorded", ha="center", va="center", fontsize=8)
            ax.set_title(head, fontsize=9)
            continue
        x = np.asarray(ev["x"], dtype=float)
        scale = 1e3 if ev["axis"] in ("distance_m", "x_m") and np.nanmax(np.abs(x)) < 1.0 else 1.0
        unit = {"distance_m": "distance", "x_m": "position along the drag line"}.get(ev["axis"], "sample")
        unit += ", mm" if scale == 1e3 else (", m" if ev["axis"] != "sample" else "")
        xs = x * scale
        resid = np.asarray(ev["residual_before"], dtype=float)
        expl = np.asarray(ev["explained"], dtype=float)
        if v.get("region") and ev.get("labels"):
            for i0, i1 in _spans(ev["labels"], v["region"]):
                ax.axvspan(xs[i0], xs[i1], color="tab:orange", alpha=0.12, lw=0)
        ax.plot(xs, resid, color="0.45", lw=0.7, label="residual before (measured - model)")
        ax.plot(xs, expl, color="tab:red", lw=1.0, label="what the cause explains (extended - model)")
        ax.plot(xs, resid - expl, color="tab:blue", lw=0.6, alpha=0.7, label="residual after")
        ax.axhline(0, color="0.3", lw=0.5)
        ax.set_xlabel(unit)
        ax.set_ylabel(f"residual of {label}" if label else "friction coefficient residual", fontsize=8)
        eb, ea = (f"{ev[k]:.2f}" if _finite(ev.get(k)) else "n/a" for k in ("error_before_pct", "error_after_pct"))
        ax.set_title(head + f"; case {ev['case']}: {eb} -> {ea} %"
                     + ("" if not v.get("region") else f" (shaded: {v['region']})"), fontsize=8)
        if v.get("signature"):
            ax.text(0.01, 0.02, textwrap.fill("signature: " + v["signature"], 130), transform=ax.transAxes,
                    fontsize=6, va="bottom", color="0.25")
        ax.legend(fontsize=6, loc="upper right")
        ax.grid(alpha=0.3)
    fig.suptitle(title, fontsize=10)
    return _save(fig, path)
