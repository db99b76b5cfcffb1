"""The friction stage's figures: thermal calibration, temperature rise, rubber, contact area, traces.

Each function draws one PNG from the stage's artefacts (tables already read
into DataFrames) and returns its path.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np
import pandas as pd

from roadtex.friction.rubber import Prony, Zener, loop_damping_N_s_m

__all__ = ["contact_area_figure", "friction_figures", "resolution_figure", "rubber_figure", "temperature_rise_figure",
           "thermal_calibration_figure", "traces_figure"]

DPI = 120


def _save(fig, path) -> Path:
    path = Path(path)
    fig.savefig(path, dpi=DPI)
    plt.close(fig)
    return path


def thermal_calibration_figure(points: pd.DataFrame, fit: Mapping, path) -> Path:
    """Reference temperature against raw counts with the quadratic fit, and the residuals."""
    fig, (ax, ar) = plt.subplots(2, 1, figsize=(6.5, 6), sharex=True, gridspec_kw={"height_ratios": [3, 1]})
    n = points["counts_mean"].to_numpy()
    ax.plot(n, points["reference_T_C"], "o", ms=4, label="reference camera")
    nn = np.linspace(n.min(), n.max(), 200)
    ax.plot(nn, fit["a_C"] + nn * (fit["b_C_per_count"] + nn * fit["c_C_per_count2"]), "-",
            label=f"quadratic fit (rms {fit['rms_C']:.2f} K)")
    ax.set_ylabel("temperature (C)")
    ax.legend()
    ax.set_title("Thermal camera calibration: water glass cooling")
    ar.axhline(0, color="0.5", lw=0.8)
    ar.plot(n, points["residual_K"], "o", ms=3)
    ar.set_xlabel("Lepton raw counts (mean over the glass)")
    ar.set_ylabel("fit - ref (K)")
    fig.tight_layout()
    return _save(fig, path)


def temperature_rise_figure(temperatures: pd.DataFrame, path) -> Path:
    """Temperature rise of the block over each run against speed, per displacement and surface."""
    surfaces = sorted(temperatures["surface"].unique())
    fig, axes = plt.subplots(1, len(surfaces), figsize=(5.5 * len(surfaces), 4), squeeze=False)
    for ax, s in zip(axes[0], surfaces):
        t = temperatures[temperatures["surface"] == s]
        for d, g in t.groupby("displacement_mm"):
            g = g.groupby("speed_m_min", as_index=False)["rise_K"].mean()
            ax.plot(g["speed_m_min"], g["rise_K"], "o-", label=f"{d:g} mm")
        ax.set_xlabel("speed (m/min)")
        ax.set_ylabel("after - before (K)")
        ax.set_title(f"Temperature rise: {s}")
        ax.legend(title="displacement")
        ax.grid(alpha=0.3)
    fig.tight_layout()
    return _save(fig, path)


def rubber_figure(damping: pd.DataFrame, record: Mapping, band_rad_s, path) -> Path:
    """Loop damping against speed (measured and both models) and the models' loss tangents.

    ``band_rad_s`` is the Klueppel frequency band (lowest, highest) of the study.
    """
    test = record["test"]
    v = np.geomspace(damping["speed_m_s"].min(), damping["speed_m_s"].max(), 60)
    prony_r = record["prony"]
    prony = Prony(prony_r["E_inf_Pa"], tuple(prony_r["E_k_Pa"]), tuple(prony_r["tau_k_s"]))
    taus = list(record["zener"]["tau_s_by_speed"].values())
    zener = Zener(record["zener"]["E_e_Pa"], record["zener"]["E_m_Pa"], float(np.median(taus)))
    k = test["shear_factor_m"]
    fig, (ax, at) = plt.subplots(1, 2, figsize=(12, 4.5))
    ax.plot(damping["speed_m_min"], damping["damping_N_s_per_m"], "ko", label="measured dF/(2v)")
    visc = loop_damping_N_s_m(prony, k, test["amplitude_m"], v, test["motion"])
    ax.plot(v * 60, visc + prony_r["friction_force_N"] / v, "-", label="Prony + rate-independent (fit)")
    ax.plot(v * 60, visc, "--", label="Prony viscoelastic part")
    ax.plot(v * 60, loop_damping_N_s_m(zener, k, test["amplitude_m"], v, test["motion"]), ":",
            label=f"Zener, median tau {zener.tau_s:.2g} s")
    ax.set_xlabel("speed (m/min)")
    ax.set_ylabel("damping (N s/m)")
    ax.set_yscale("log")
    ax.legend(fontsize=8)
    ax.set_title("Hysteresis test: loop damping")
    w = np.geomspace(1e-2, 1e9, 400)
    at.loglog(w, zener.tan_delta(w), label="Zener (thesis moduli, median tau)")
    at.loglog(w, prony.tan_delta(w), label="broad Prony (fit)")
    at.axvspan(band_rad_s[0], band_rad_s[1], color="0.85", label="Klueppel band of the study")
    at.set_xlabel("angular frequency (rad/s)")
    at.set_ylabel("tan delta")
    at.legend(fontsize=8)
    at.set_title("Loss tangent at the reference temperature")
    fig.tight_layout()
    return _save(fig, path)


def contact_area_figure(areas: pd.DataFrame, face_area_m2: float | None, path) -> Path:
    """Imprint contact area against vertical displacement."""
    fig, ax = plt.subplots(figsize=(5.5, 4))
    ax.plot(areas["displacement_mm"], areas["contact_area_m2"] * 1e6, "o-", label="imprint")
    if face_area_m2:
        ax.axhline(face_area_m2 * 1e6, color="0.5", ls="--", label="block face")
    ax.set_xlabel("vertical displacement (mm)")
    ax.set_ylabel("contact area (mm$^2$)")
    ax.set_ylim(bottom=0)
    ax.legend()
    ax.grid(alpha=0.3)
    ax.set_title("Contact area from the imprints")
    fig.tight_layout()
    return _save(fig, path)


def resolution_figure(tables: Mapping, path) -> Path:
    """Eq. 22 error against scan resolution per speed (Tables 7 and 9)."""
    names = sorted(tables)
    fig, axes = plt.subplots(1, max(len(names), 1), figsize=(5.5 * max(len(names), 1), 4), squeeze=False)
    for ax, name in zip(axes[0], names):
        df = tables[name]
        cols = [c for c in df.columns if c.startswith("res_")]
        res = [float(c[4:-6]) for c in cols]
        for _, row in df.iterrows():
            ax.plot(res, [row[c] for c in cols], "o-", ms=3, label=f"{row['velocity_m_per_min']:g} m/min")
        ax.set_xlabel("scan resolution (mm)")
        ax.set_ylabel("Eq. 22 error (%)")
        ax.set_title(name.replace("_", " "))
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7, ncol=2)
    fig.tight_layout()
    return _save(fig, path)


def traces_figure(surface: str, positions: pd.DataFrame, trend: pd.DataFrame, estimates: Mapping, column: str,
                  profile_x_m, profile_z_m, path) -> Path:
    """Friction along the drag line per displacement: experiments, trend line and estimates, with the topography.

    ``estimates`` maps ``(displacement_mm, speed_m_min)`` to estimate frames
    at the scan's own resolution; ``profile_*`` is the scan's height along the
    drag line.
    """
    displacements = sorted(positions["displacement_mm"].unique())
    speeds = sorted(positions["speed_m_min"].unique())
    cmap = plt.get_cmap("viridis")
    colour = {v: cmap(i / max(len(speeds) - 1, 1)) for i, v in enumerate(speeds)}
    fig, axes = plt.subplots(len(displacements) + 1, 1, figsize=(10, 3 * len(displacements) + 2.5), sharex=True)
    for ax, d in zip(axes, displacements):
        for v in speeds:
            e = positions[(positions["displacement_mm"] == d) & (positions["speed_m_min"] == v)]
            ax.plot(e["x_m"] * 1e3, e["mu_experimental"], "-", color=colour[v], lw=0.7, alpha=0.7)
            est = estimates.get((d, v))
            if est is not None:
                ax.plot(est["x_m"] * 1e3, est[column], "--", color=colour[v], lw=1.0)
        t = trend[trend["displacement_mm"] == d]
        ax.plot(t["x_m"] * 1e3, t["mu_trend"], "k-", lw=2, label="trend line (mean over speeds)")
        # Estimates can spike far above the experiments (a joint's flanks): clip the axis
        # where the experiments stay readable and say so.
        exp_max = float(np.nanmax(positions.loc[positions["displacement_mm"] == d, "mu_experimental"]))
        est_vals = np.concatenate([np.asarray(e[column], dtype=float) for (dd, _), e in estimates.items() if dd == d]
                                  or [np.zeros(1)])
        top = max(1.3 * exp_max, float(np.nanpercentile(est_vals, 90)) * 1.1 if np.isfinite(est_vals).any() else 0)
        if np.nanmax(est_vals) > 1.5 * top:
            ax.set_ylim(0, top)
            ax.text(0.01, 0.95, f"estimates clipped (max {np.nanmax(est_vals):.3g})", transform=ax.transAxes,
                    va="top", fontsize=8)
        ax.plot([], [], "-", color="0.4", lw=0.7, label="experiment, per speed")
        ax.plot([], [], "--", color="0.4", label=f"estimate ({column}), per speed")
        ax.set_ylabel("mu")
        ax.set_title(f"{surface}, {d:g} mm (colour: {speeds[0]:g} to {speeds[-1]:g} m/min)")
        ax.legend(fontsize=8, loc="upper right")
        ax.grid(alpha=0.3)
    ax = axes[-1]
    ax.plot(np.asarray(profile_x_m) * 1e3, np.asarray(profile_z_m) * 1e3, "0.3", lw=0.6)
    ax.set_ylabel("height (mm)")
    ax.set_xlabel("position along the drag line (mm)")
    ax.set_title("Scanned topography along the drag line")
    ax.grid(alpha=0.3)
    if math.isfinite(float(np.nanmax(np.abs(profile_z_m)) if np.size(profile_z_m) else float("nan"))):
        ax.set_ylim(np.nanmin(profile_z_m) * 1.1e3, np.nanmax(profile_z_m) * 1.1e3)
    fig.tight_layout()
    return _save(fig, path)


def friction_figures(inputs, outputs: Mapping, surfaces, tables_config: Mapping) -> list[Path]:
    """Every figure of the stage from its artefact files (rule ``plot_friction``).

    ``inputs`` has the rule's named inputs (``points``, ``fit``, ``temperatures``,
    ``damping``, ``rubber``, ``areas``, ``scans``, ``positions``, ``trends``,
    ``estimates``, ``tables``); ``outputs`` maps figure stems to paths.
    """
    import json

    from roadtex.friction.scan import read_scan
    from roadtex.friction.study import estimate_column, load_estimates

    written = [thermal_calibration_figure(pd.read_csv(inputs.points), json.loads(Path(inputs.fit).read_text()),
                                          outputs["thermal_calibration"]),
               temperature_rise_figure(pd.read_csv(inputs.temperatures), outputs["temperature_rise"])]
    estimates, conditions = load_estimates(inputs.estimates)
    metas = [df.attrs["meta"] for df in estimates.values()]
    sp = metas[0]["spectra_params"]
    # The Klueppel band of the study: 2 pi v / block length to 2 pi v / (lambda_min_steps * finest step).
    dx = min(k[3] for k in estimates) * 1e-3
    band = (2 * math.pi * conditions["speed_m_min"].min() / 60 / sp["block_length_m"],
            2 * math.pi * conditions["speed_m_min"].max() / 60 / (sp["lambda_min_steps"] * dx))
    written.append(rubber_figure(pd.read_csv(inputs.damping), json.loads(Path(inputs.rubber).read_text()), band,
                                 outputs["rubber"]))
    written.append(contact_area_figure(pd.read_csv(inputs.areas), sp["block_length_m"] * sp["block_width_m"],
                                       outputs["contact_area"]))
    written.append(resolution_figure({Path(t).stem: pd.read_csv(t) for t in inputs.tables
                                      if "resolution" in Path(t).stem}, outputs["resolution"]))
    column = estimate_column(tables_config["estimator"], tables_config["rubber_model"])
    for s, scan_path, pos, tr in zip(surfaces, inputs.scans, inputs.positions, inputs.trends):
        native = min(k[3] for k in estimates if k[0] == s)
        est = {(k[1], k[2]): df for k, df in estimates.items() if k[0] == s and k[3] == native}
        scan = read_scan(scan_path)
        y = next(m for m in metas if m["surface"] == s)["spectra_params"]["y_centre_m"]
        j = int(np.clip(round((y - scan.y0_m) / scan.dy_m), 0, scan.shape[1] - 1))
        written.append(traces_figure(s, pd.read_parquet(pos), pd.read_parquet(tr), est, column, scan.x_m,
                                     scan.z_m[:, j], outputs[f"traces_{s}"]))
    return written
