"""The friction study: the conditions of each estimate and Tables 6-9 from the stage's artefacts.

Each estimate (surface, displacement, speed, scan resolution) runs at the
conditions the bench measured for that displacement and speed
(:func:`estimate_conditions`):

* speed: the CNC feed of the runs (m/min / 60);
* nominal pressure ``sigma0 = Fz / A(d)``: the mean normal force in steady
  sliding over the repeats, over the imprint area at that displacement;
* rubber temperature: the thermal camera's block mean in the frame after the
  run (``temperature_source: after``, the thesis's "local surface
  temperature"), averaged over the repeats; ``before``, or ``reference`` (the
  master curve's own temperature: no WLF shift) for sensitivity studies.

The tables compare the configured estimator and rubber model
(``mu_<estimator>_<rubber>`` columns of the estimate files) with the
references of :mod:`roadtex.tables.friction_tables`.
"""

from __future__ import annotations

import math
from collections.abc import Mapping

import numpy as np
import pandas as pd

from roadtex.friction.rubber_fit import contact_area_at
from roadtex.tables import friction_tables as ftab

__all__ = [
    "ESTIMATE_RUBBER_KEYS",
    "spectra_config",
    "TEMPERATURE_SOURCES",
    "estimate_all_models",
    "estimate_column",
    "estimate_conditions",
    "estimate_params",
    "friction_tables",
    "load_estimates",
    "model_comparison",
    "spectra_params",
    "study_layout",
]

TEMPERATURE_SOURCES = ("after", "before", "reference")
_RTOL = 1e-9


def _select(df: pd.DataFrame, displacement_mm: float, speed_m_min: float) -> pd.DataFrame:
    use = np.isclose(df["displacement_mm"], displacement_mm, rtol=_RTOL) & np.isclose(
        df["speed_m_min"], speed_m_min, rtol=_RTOL)
    return df[use]


def estimate_conditions(runs: pd.DataFrame, temperatures: pd.DataFrame, areas: pd.DataFrame, surface: str,
                        displacement_mm: float, speed_m_min: float, temperature_source: str = "after",
                        reference_C: float | None = None) -> dict:
    """Speed, load, pressure and rubber temperature of one estimate (see the module notes).

    Parameters
    ----------
    runs : DataFrame
        :func:`roadtex.friction.experiment.run_summary` of the surface.
    temperatures : DataFrame
        The thermal stage's per-run table (``run``, ``T_before_C``,
        ``T_after_C``).
    areas : DataFrame
        ``displacement_mm``, ``contact_area_m2`` (imprints).
    surface : str
    displacement_mm, speed_m_min : float
    temperature_source : {"after", "before", "reference"}
    reference_C : float, optional
        The rubber's reference temperature, needed with ``"reference"``.

    Raises
    ------
    ValueError
        No run at that displacement and speed, a run without temperatures,
        or a displacement no imprint covers.
    """
    if temperature_source not in TEMPERATURE_SOURCES:
        raise ValueError(f"temperature_source must be one of {TEMPERATURE_SOURCES}, got {temperature_source!r}")
    sel = _select(runs[runs["surface"] == surface], displacement_mm, speed_m_min)
    if sel.empty:
        raise ValueError(f"no drag run on {surface} at {displacement_mm:g} mm and {speed_m_min:g} m/min")
    fz = float(sel["fz_mean_N"].mean())
    cop = sel["cop_offset_mm"].dropna() if "cop_offset_mm" in sel.columns else pd.Series(dtype=float)
    area = contact_area_at(areas, displacement_mm)
    if temperature_source == "reference":
        if reference_C is None or not math.isfinite(reference_C):
            raise ValueError("temperature_source 'reference' needs the rubber's reference temperature")
        temperature = float(reference_C)
    else:
        col = f"T_{temperature_source}_C"
        t = temperatures.set_index("run").reindex(sel["run"])[col]
        if t.isna().any():
            missing = t[t.isna()].index.tolist()
            raise ValueError(f"runs {missing} have no '{temperature_source}' thermal frame")
        temperature = float(t.mean())
    return {"surface": surface, "displacement_mm": float(displacement_mm), "speed_m_min": float(speed_m_min),
            "speed_m_s": float(speed_m_min) / 60.0, "fz_N": fz, "contact_area_m2": area, "sigma0_Pa": fz / area,
            "temperature_C": temperature, "temperature_source": temperature_source, "runs": sel["run"].tolist(),
            "cop_offset_mm": float(cop.mean()) if cop.size else None}


def estimate_column(estimator: str, rubber_model: str) -> str:
    """Column of an estimate file: ``mu_<estimator>_<rubber>``."""
    return f"mu_{estimator}_{rubber_model}"


def _experiment_cells(positions: pd.DataFrame, displacements, speeds) -> dict:
    out = {}
    for d in displacements:
        for v in speeds:
            sel = _select(positions, d, v)
            if sel.empty:
                raise ValueError(f"no experiment at {d:g} mm and {v:g} m/min")
            out[(d, v)] = sel[["x_m", "mu_experimental"]].reset_index(drop=True)
    return out


def _trend_cells(trend: pd.DataFrame, displacements) -> dict:
    out = {}
    for d in displacements:
        sel = trend[np.isclose(trend["displacement_mm"], d, rtol=_RTOL)]
        if sel.empty:
            raise ValueError(f"no trend line at {d:g} mm")
        out[(d,)] = sel[["x_m", "mu_trend"]].reset_index(drop=True)
    return out


def _estimate(estimates: Mapping, key):
    try:
        return estimates[key]
    except KeyError:
        raise ValueError(f"no estimate for {key[0]} at {key[1]:g} mm, {key[2]:g} m/min and {key[3]:g} mm "
                         "resolution") from None


def friction_tables(estimates: Mapping, experiments: Mapping, study: Mapping, column: str) -> dict:
    """Tables 6-9 from the estimates and experiments.

    Parameters
    ----------
    estimates : mapping
        ``(surface, displacement_mm, speed_m_min, resolution_mm) -> DataFrame``
        of estimate files.
    experiments : mapping
        ``surface -> (positions, trend)`` of
        :func:`roadtex.friction.experiment.surface_experiment`.
    study : mapping
        ``speeds_m_min`` (a list, or ``surface -> list``), ``displacements_mm`` (``surface -> list``),
        ``native_mm`` (``surface -> resolution``), ``resolutions_mm``
        (``surface -> list`` incl. native) and ``resolution_displacement_mm``.
    column : str
        Estimate column compared (:func:`estimate_column`).

    Returns
    -------
    dict
        ``name -> (DataFrame, title)`` for the tables whose surface is in the
        study: ``table6_concrete_displacement``, ``table7_concrete_resolution``,
        ``table8_paving_displacement``, ``table9_paving_resolution``.
    """
    out = {}
    for surface, (n_disp, n_res, reference) in {"concrete": (6, 7, ftab.TABLE6_REFERENCE),
                                               "paving": (8, 9, ftab.TABLE8_REFERENCE)}.items():
        if surface not in experiments:
            continue
        positions, trend = experiments[surface]
        speeds = study["speeds_m_min"]
        speeds = [float(v) for v in (speeds[surface] if isinstance(speeds, Mapping) else speeds)]
        displacements = [float(d) for d in study["displacements_mm"][surface]]
        native = float(study["native_mm"][surface])
        d_res = study["resolution_displacement_mm"]
        d_res = float(d_res[surface]) if isinstance(d_res, Mapping) else float(d_res)
        est = {(d, v): _estimate(estimates, (surface, d, v, native)) for d in displacements for v in speeds}
        exp = _experiment_cells(positions, displacements, speeds)
        trends = _trend_cells(trend, displacements)
        t_disp = ftab.table6_or_8(est, exp, trends, displacements, speeds, reference=reference,
                                  estimator_column=column)
        out[f"table{n_disp}_{surface}_displacement"] = (
            t_disp, f"Table {n_disp}: {surface}, Eq. 22 error of estimation and experiment per displacement")
        if d_res not in displacements:
            continue
        resolutions = [float(r) for r in study["resolutions_mm"][surface]]
        by_res = {(r, v): _estimate(estimates, (surface, d_res, v, r)) for r in resolutions for v in speeds}
        grid = exp[(d_res, speeds[0])]["x_m"].to_numpy()
        exp_res = {(v,): exp[(d_res, v)] for v in speeds}
        if surface == "concrete":
            t_res = ftab.table7_or_9(by_res, ftab.TABLE7_REFERENCE, resolutions, speeds, positions_m=grid,
                                     experiments=exp_res, estimator_column=column)
        else:
            t_res = ftab.table7_or_9(by_res, trends[(d_res,)], resolutions, speeds, experiments=exp_res,
                                     estimator_column=column)
        out[f"table{n_res}_{surface}_resolution"] = (
            t_res, f"Table {n_res}: {surface}, Eq. 22 error of the estimation at {d_res:g} mm per scan resolution")
    return out


def model_comparison(estimates: Mapping, experiments: Mapping, study: Mapping, columns) -> pd.DataFrame:
    """Mean Eq. 22 error over the speeds of each estimator and rubber model, per surface and displacement.

    Same references and positions as Tables 6 and 8 (native resolution);
    ``columns`` lists the estimate columns compared. Returns ``surface``,
    ``displacement_mm``, ``model`` (the column), ``mean_error_pct``,
    ``min_error_pct``, ``max_error_pct`` and ``experimental_mean_error_pct``.
    """
    rows = []
    for col in columns:
        tables = friction_tables(estimates, experiments, {**study, "resolution_displacement_mm": float("nan")}, col)
        tables = {k: v for k, v in tables.items() if k.endswith("_displacement")}
        for name, (df, _title) in tables.items():
            surface = name.split("_")[1]
            for d in study["displacements_mm"][surface]:
                e = df[f"disp{float(d):g}_estimation_pct"]
                x = df[f"disp{float(d):g}_experimental_pct"]
                rows.append({"surface": surface, "displacement_mm": float(d), "model": col,
                             "mean_error_pct": float(e.mean()), "min_error_pct": float(e.min()),
                             "max_error_pct": float(e.max()), "experimental_mean_error_pct": float(x.mean())})
    return pd.DataFrame(rows)


#: ``friction.estimate`` config keys that are not :class:`EstimateParams` fields as named.
_MM_KEYS = {"drag_step_mm": "drag_step_m"}
#: Keys of ``friction.rubber`` the estimate takes (the rest shape the fit).
ESTIMATE_RUBBER_KEYS = ("reference_temperature_C",)


def _si_values(estimate_config: Mapping) -> dict:
    """``friction.estimate`` keys as :class:`EstimateParams` fields (mm keys to m)."""
    return {_MM_KEYS.get(k, k): (v * 1e-3 if k in _MM_KEYS else v) for k, v in estimate_config.items()}


def spectra_config(estimate_config: Mapping) -> dict:
    """The keys of ``friction.estimate`` that shape the window spectra (the rule's params: a change
    of the friction model's own settings then leaves the spectra alone)."""
    from roadtex.friction.estimate import SPECTRA_FIELDS

    return {k: v for k, v in estimate_config.items() if _MM_KEYS.get(k, k) in SPECTRA_FIELDS}


def spectra_params(estimate_config: Mapping, fill_max_gap_points, geometry: Mapping):
    """:class:`~roadtex.friction.estimate.EstimateParams` of a window-spectra job.

    ``estimate_config`` is ``friction.estimate``; ``geometry`` the surface's
    :func:`roadtex.friction.campaign_inputs.block_and_line`.
    """
    from roadtex.friction.estimate import EstimateParams

    values = _si_values(estimate_config)
    values.update(block_length_m=float(geometry["block_length_m"]), block_width_m=float(geometry["block_width_m"]),
                  y_centre_m=float(geometry["y_m"]), fill_max_gap_points=fill_max_gap_points)
    return EstimateParams.from_config(values)


def estimate_params(spectra, estimate_config: Mapping, rubber_config: Mapping, rubber_model: str,
                    rubber_params: Mapping):
    """Parameters of one estimate: the spectra's own shape fields, the rest from the config."""
    from roadtex.friction.estimate import SPECTRA_FIELDS, EstimateParams

    values = {k: v for k, v in _si_values(estimate_config).items() if k not in SPECTRA_FIELDS}
    values.update(spectra.params)
    values.update(reference_temperature_C=float(rubber_config["reference_temperature_C"]), rubber_model=rubber_model,
                  rubber_params=dict(rubber_params))
    return EstimateParams.from_config(values)


def load_estimates(paths) -> tuple[dict, pd.DataFrame]:
    """Estimate files (parquet with their JSON sidecars) keyed by (surface, d, v, resolution), and their conditions.

    Returns
    -------
    estimates : dict
        ``(surface, displacement_mm, speed_m_min, resolution_mm) -> DataFrame``;
        each frame's ``attrs["meta"]`` is its sidecar.
    conditions : DataFrame
        One row per estimate: the key, ``fz_N``, ``contact_area_m2``,
        ``sigma0_Pa``, ``temperature_C``, ``log10_aT`` and the mean of every
        ``mu_*`` column.
    """
    import json
    from pathlib import Path

    estimates, rows = {}, []
    for p in sorted(str(x) for x in paths):
        if not p.endswith(".parquet"):
            continue
        meta = json.loads(Path(p[: -len(".parquet")] + ".json").read_text())
        df = pd.read_parquet(p)
        df.attrs["meta"] = meta
        key = (meta["surface"], float(meta["displacement_mm"]), float(meta["speed_m_min"]),
               float(meta["resolution_mm"]))
        estimates[key] = df
        c = meta["conditions"]
        row = {"surface": key[0], "displacement_mm": key[1], "speed_m_min": key[2], "resolution_mm": key[3],
               "fz_N": c["fz_N"], "contact_area_m2": c["contact_area_m2"], "sigma0_Pa": c["sigma0_Pa"],
               "temperature_C": c["temperature_C"]}
        for model, m in sorted(meta["models"].items()):
            row[f"log10_aT_{model}"] = m["wlf"].get("log10_aT")
        for col in df.columns:
            if col.startswith("mu_"):
                row[f"{col}_mean"] = float(df[col].mean())
        rows.append(row)
    conditions = pd.DataFrame(rows).sort_values(["surface", "displacement_mm", "speed_m_min", "resolution_mm"],
                                                ignore_index=True)
    return estimates, conditions


def study_layout(estimates: Mapping, resolution_displacement_mm=None) -> dict:
    """The study's axes from the estimates present: speeds, displacements, resolutions per surface."""
    surfaces = sorted({k[0] for k in estimates})
    disp = {s: sorted({k[1] for k in estimates if k[0] == s}) for s in surfaces}
    res = {s: sorted({k[3] for k in estimates if k[0] == s}) for s in surfaces}
    # Each surface's own speeds: the two blocks need not share them.
    speeds = {s: sorted({k[2] for k in estimates if k[0] == s}) for s in surfaces}
    layout = {"speeds_m_min": speeds, "displacements_mm": disp, "resolutions_mm": res,
              "native_mm": {s: res[s][0] for s in surfaces}}
    if resolution_displacement_mm is None:
        layout["resolution_displacement_mm"] = {s: max(disp[s]) for s in surfaces}
    else:
        layout["resolution_displacement_mm"] = {s: float(resolution_displacement_mm) for s in surfaces}
    return layout


def estimate_all_models(spectra, record: Mapping, conditions: Mapping, estimate_config: Mapping,
                        rubber_config: Mapping, speed_m_min: float) -> tuple[pd.DataFrame, dict, list]:
    """Both estimators with both rubber models at one measured condition.

    Returns
    -------
    frame : DataFrame
        ``x_m``, ``mu_<estimator>_<rubber>``, ``z_p_<rubber>_m``,
        ``rms_top_m``, ``window_valid_fraction``.
    models : dict
        Per rubber: NaN reasons, flat and total windows, the WLF record and
        the rubber parameters.
    warnings : list of str
        Warnings raised (e.g. WLF below Tg), prefixed with the rubber.
    """
    import warnings as _warnings

    from roadtex.friction.estimate import estimate_from_spectra
    from roadtex.friction.rubber_fit import RUBBER_MODELS, rubber_for_speed

    frame, models, messages = None, {}, []
    for model in RUBBER_MODELS:
        name, rubber_params = rubber_for_speed(record, model, speed_m_min)
        params = estimate_params(spectra, estimate_config, rubber_config, name, rubber_params)
        with _warnings.catch_warnings(record=True) as caught:
            _warnings.simplefilter("always")
            est = estimate_from_spectra(spectra, conditions["speed_m_s"], conditions["sigma0_Pa"],
                                        conditions["temperature_C"], None, params)
        messages += [f"{model}: {c.message}" for c in caught]
        renamed = est.rename(columns={"mu_klueppel": f"mu_klueppel_{model}", "mu_persson": f"mu_persson_{model}",
                                      "z_p_m": f"z_p_{model}_m"})
        frame = renamed if frame is None else frame.merge(
            renamed[["x_m", f"mu_klueppel_{model}", f"mu_persson_{model}", f"z_p_{model}_m"]], on="x_m")
        models[model] = {k: est.attrs[k] for k in ("nan_reasons", "flat_windows", "n_windows", "wlf",
                                                   "modulus_evaluations")}
        models[model]["rubber_params"] = rubber_params
    return frame, models, messages


MODELS_TITLE = "Friction estimators and rubber models: Eq. 22 error over the speeds"
MODELS_NOTE = ("Mean, min and max over the speeds of the Table 6/8 estimation error of each estimate column "
               "(mu_<estimator>_<rubber>) at the scan's own resolution; the experimental column is the "
               "experiment's error against the same reference.")
CONDITIONS_TITLE = "Friction estimates: measured conditions and mean mu"
CONDITIONS_NOTE = ("fz_N is the mean normal force in steady sliding over the repeats, sigma0_Pa = fz_N / "
                   "contact_area_m2 (imprint), temperature_C the block's mean in the thermal frame after the run "
                   "(config friction.temperature_source); log10_aT the WLF shift from the rubber's reference "
                   "temperature.")


def study_tables(estimates: Mapping, experiments: Mapping, tables_config: Mapping, names) -> dict:
    """Tables 6-9 named in ``names`` and the model comparison: ``name -> (DataFrame, title, notes)``.

    Raises ValueError naming a table that cannot be built (its displacement has no runs).
    """
    layout = study_layout(estimates, tables_config["resolution_displacement_mm"])
    column = estimate_column(tables_config["estimator"], tables_config["rubber_model"])
    built = friction_tables(estimates, experiments, layout, column)
    missing = [n for n in names if n not in built]
    if missing:
        raise ValueError(f"tables {missing} could not be built: their displacement "
                         f"{layout['resolution_displacement_mm']} mm has no drag runs")
    out = {n: (built[n][0], built[n][1], f"Estimator column {column} (config friction.tables).") for n in names}
    columns = sorted(c for c in next(iter(estimates.values())).columns if c.startswith("mu_"))
    out["friction_models"] = (model_comparison(estimates, experiments, layout, columns), MODELS_TITLE, MODELS_NOTE)
    return out
