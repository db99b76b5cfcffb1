"""Tables 2-5 of the thesis: Eq. 22 percentage errors between vehicle runs.

Runs are passed in as ``runs[(vehicle, road_mm, speed_kmh, tyre)] = (series, meta)``
(see :func:`load_run`); measured repeats as a list of ``(series, meta)``. Every table
has one row per (window, channel) with the thesis's percentage column names
(``road_15mm_pct``, ``speed_60kmh_pct``, ...), and an ``unstable_runs`` column.

Unstable runs (``meta["stable"]`` false) are still compared, because the thesis
reports them too, but every row whose numbers involve one lists it in
``unstable_runs`` (``"; "``-separated run labels, empty when all are stable), so a
flagged number is never read without its warning.
"""

from __future__ import annotations

import json
from collections.abc import Mapping
from pathlib import Path

import numpy as np
import pandas as pd

from roadtex.errors import InputError
from roadtex.tables.markdown import write_table
from roadtex.tables.percentage_error import (
    DEFAULT_COMPARE_PARAMS,
    WINDOWS,
    compare,
    compare_params,
)

#: Display names of the six wheel-force channels and their column suffixes.
CHANNELS = {"Fx": "fx_N", "Fy": "fy_N", "Fz": "fz_N", "Mx": "mx_N_m", "My": "my_N_m", "Mz": "mz_N_m"}
#: Table 2 reports the forces only (thesis layout).
FORCE_CHANNELS = ("Fx", "Fy", "Fz")

#: Per-wheel series columns every run must hold (simulations also ``{wheel}_in_contact``).
WHEEL_COLUMNS = ("x_m", "fx_N", "fy_N", "fz_N", "mx_N_m", "my_N_m", "mz_N_m", "angle_rad")
SERIES_COLUMNS = ("time_s", "distance_m")
META_KEYS = ("vehicle", "section", "road_resolution_mm", "speed_kmh", "tyre_resolution", "wheels",
             "measured_wheel", "segments", "stable", "message")
MEASURED = "measured"

#: Default run selection of the tables (the thesis's study design).
#:
#: speed_kmh
#:     Speed of Tables 2-5, km/h.
#: reference_road_mm
#:     Road resolution every coarser road is compared with, mm.
#: roads_mm
#:     Coarser road resolutions of Tables 3 and 5, mm.
#: all_roads_mm
#:     Road resolutions of Table 4 (against the measurement), mm.
#: tyre_roads_mm
#:     Roads of Table 2, mm.
#: reference_tyre, test_tyres
#:     Tyre resolutions of Table 2.
#: speed_road_mm
#:     Road compared with the reference road in the speed table, mm.
#: speeds_kmh
#:     Speeds of the speed table, km/h; None: every speed present in the runs.
DEFAULT_TABLE_PARAMS: dict = {
    "speed_kmh": 5,
    "reference_road_mm": 1,
    "roads_mm": (5, 10, 15),
    "all_roads_mm": (1, 5, 10, 15),
    "tyre_roads_mm": (1, 15),
    "reference_tyre": "standard",
    "test_tyres": ("half", "double"),
    "speed_road_mm": 15,
    "speeds_kmh": None,
}


def _split_params(params: Mapping | None) -> tuple[dict, dict]:
    """(table selection, comparison parameters) from one mapping holding either kind of key."""
    params = dict(params or {})
    table = {**DEFAULT_TABLE_PARAMS, **{k: v for k, v in params.items() if k in DEFAULT_TABLE_PARAMS}}
    comp = compare_params({k: v for k, v in params.items() if k not in DEFAULT_TABLE_PARAMS})
    return table, comp


def _num(v) -> str:
    """A whole number without a trailing ``.0`` (column names, labels)."""
    v = float(v)
    return str(int(v)) if v.is_integer() else f"{v:g}"


def run_label(key) -> str:
    """Readable name of a run key, e.g. ``quarter_car 15mm 60kmh standard``."""
    vehicle, road, speed, tyre = key
    return f"{vehicle} {_num(road)}mm {_num(speed)}kmh {tyre}"


def _get(runs: Mapping, key) -> tuple[pd.DataFrame, dict]:
    if key not in runs:
        raise ValueError(f"missing run {key!r} ({run_label(key)}; key is (vehicle, road_mm, speed_kmh, tyre))")
    return runs[key]


def _unstable(labelled) -> list[str]:
    return [label for label, meta in labelled if not meta.get("stable", True)]


def _pair_errors(reference, test, channels, window, comp) -> tuple[dict, float]:
    (ref_s, ref_m), (tst_s, tst_m) = reference, test
    c = compare(ref_s, tst_s, ref_m["measured_wheel"], tst_m["measured_wheel"],
                [CHANNELS[ch] for ch in channels], window, comp, ref_m["segments"])
    return {ch: c.errors_pct[CHANNELS[ch]] for ch in channels}, c.offset_m


def _rows(columns: dict, channels, windows, unstable: list[str], extra: dict | None = None) -> list[dict]:
    """Rows per (window, channel) from ``columns[name][window][channel]``."""
    rows = []
    for w in windows:
        for ch in channels:
            row = {"window": w, "channel": ch, **(extra or {})}
            row.update({name: by_window[w][ch] for name, by_window in columns.items()})
            row["unstable_runs"] = "; ".join(unstable)
            rows.append(row)
    return rows


def _against_reference(runs, ref_key, test_keys: dict, channels, comp, windows=WINDOWS):
    """Columns ``name -> window -> channel -> %`` of each test run against one reference run."""
    ref = _get(runs, ref_key)
    tests = {name: _get(runs, key) for name, key in test_keys.items()}
    columns = {name: {w: _pair_errors(ref, t, channels, w, comp)[0] for w in windows} for name, t in tests.items()}
    used = [(run_label(ref_key), ref[1])] + [(run_label(k), runs[k][1]) for k in test_keys.values()]
    return columns, sorted(set(_unstable(used)))


def table2_tyre_resolution(runs: Mapping, params: Mapping | None = None) -> pd.DataFrame:
    """Table 2: each test tyre against the reference tyre on the same road (quarter car).

    Columns: ``window``, ``channel`` (Fx, Fy, Fz), ``tyre_resolution``,
    ``road_{r}mm_pct`` per road of ``tyre_roads_mm``, ``unstable_runs``.
    """
    tp, comp = _split_params(params)
    v = tp["speed_kmh"]
    rows = []
    for tyre in tp["test_tyres"]:
        columns, unstable = {}, set()
        for road in tp["tyre_roads_mm"]:
            ref_key = ("quarter_car", road, v, tp["reference_tyre"])
            col, bad = _against_reference(runs, ref_key, {f"road_{_num(road)}mm_pct": ("quarter_car", road, v, tyre)},
                                          FORCE_CHANNELS, comp)
            columns.update(col)
            unstable.update(bad)
        rows += _rows(columns, FORCE_CHANNELS, WINDOWS, sorted(unstable), {"tyre_resolution": tyre})
    df = pd.DataFrame(rows)
    df["window"] = pd.Categorical(df["window"], WINDOWS, ordered=True)
    df = df.sort_values(["window", "channel"], kind="stable").reset_index(drop=True)
    df["window"] = df["window"].astype(str)
    return df


def _road_table(runs, vehicle, params) -> pd.DataFrame:
    tp, comp = _split_params(params)
    v, ref_road, tyre = tp["speed_kmh"], tp["reference_road_mm"], tp["reference_tyre"]
    tests = {f"road_{_num(r)}mm_pct": (vehicle, r, v, tyre) for r in tp["roads_mm"]}
    columns, unstable = _against_reference(runs, (vehicle, ref_road, v, tyre), tests, CHANNELS, comp)
    return pd.DataFrame(_rows(columns, CHANNELS, WINDOWS, unstable))


def table3_road_resolution(runs: Mapping, params: Mapping | None = None) -> pd.DataFrame:
    """Table 3: quarter car, reference tyre, each coarser road against the reference road (six channels)."""
    return _road_table(runs, "quarter_car", params)


def table5_trailer_vs_1mm(runs: Mapping, params: Mapping | None = None) -> pd.DataFrame:
    """Table 5: trailer, reference tyre, each coarser road against the reference road (six channels)."""
    return _road_table(runs, "trailer", params)


def speed_table(runs: Mapping, params: Mapping | None = None) -> pd.DataFrame:
    """The speed study: quarter car, reference tyre, ``speed_road_mm`` against the reference road at each speed.

    Columns ``speed_{v}kmh_pct`` for each speed in ``speeds_kmh`` (default: every
    speed with a quarter-car run of the reference tyre), ascending.
    """
    tp, comp = _split_params(params)
    tyre, ref_road, road = tp["reference_tyre"], tp["reference_road_mm"], tp["speed_road_mm"]
    speeds = tp["speeds_kmh"]
    if speeds is None:
        speeds = sorted({k[2] for k in runs if k[0] == "quarter_car" and k[3] == tyre and k[1] in (ref_road, road)})
    if not speeds:
        raise ValueError(f"missing runs: no quarter_car run with the {tyre} tyre on the {_num(ref_road)} mm "
                         f"or {_num(road)} mm road")
    columns, unstable = {}, set()
    for v in sorted(speeds):
        col, bad = _against_reference(runs, ("quarter_car", ref_road, v, tyre),
                                      {f"speed_{_num(v)}kmh_pct": ("quarter_car", road, v, tyre)}, CHANNELS, comp)
        columns.update(col)
        unstable.update(bad)
    return pd.DataFrame(_rows(columns, CHANNELS, WINDOWS, sorted(unstable)))


def table4_trailer_vs_measured(runs: Mapping, measured: list, params: Mapping | None = None,
                               extended: tuple | None = None, training_repeats: int | None = None) -> pd.DataFrame:
    """Table 4: trailer, reference tyre, every road against each measured repeat (aligned on distance).

    Each simulation is compared with every repeat (the repeat is the reference of
    Eq. 22) after aligning the simulation on distance (``align`` is forced on: a
    measured log's distance origin is not exact). Columns per road:
    ``road_{r}mm_pct`` the mean over repeats, ``road_{r}mm_spread_pct`` the range
    (max - min) over repeats (0 for one repeat), ``road_{r}mm_max_abs_offset_mm`` the
    largest alignment shift applied (a check that alignment stayed plausible); then
    ``n_repeats`` and ``unstable_runs``.

    With the diagnosis's ``extended`` run (series, meta) and its
    ``training_repeats``, two more columns compare on the held-out repeats only
    (those numbered above ``training_repeats``, which the extension was not
    fitted on): ``road_{r}mm_heldout_pct`` the baseline at the extended run's
    road ``r`` and ``extended_{r}mm_heldout_pct`` the extended model.
    """
    if not measured:
        raise ValueError("missing measured runs: Table 4 needs at least one measured repeat")
    tp, comp = _split_params(params)
    comp = {**comp, "align": True}
    v, tyre = tp["speed_kmh"], tp["reference_tyre"]
    keys = {r: ("trailer", r, v, tyre) for r in tp["all_roads_mm"]}
    sims = {r: _get(runs, k) for r, k in keys.items()}
    rows = []
    for w in WINDOWS:
        per_road = {}
        for r, sim in sims.items():
            results = [_pair_errors(rep, sim, CHANNELS, w, comp) for rep in measured]
            per_road[r] = results
        for ch in CHANNELS:
            row = {"window": w, "channel": ch}
            for r, results in per_road.items():
                vals = np.array([e[ch] for e, _ in results])
                name = f"road_{_num(r)}mm"
                row[f"{name}_pct"] = float(vals.mean())
                row[f"{name}_spread_pct"] = float(vals.max() - vals.min())
                row[f"{name}_max_abs_offset_mm"] = float(max(abs(off) for _, off in results) * 1e3)
            rows.append(row)
    used = [(run_label(k), runs[k][1]) for k in keys.values()]
    used += [(f"measured repeat {i + 1}", m) for i, (_, m) in enumerate(measured)]
    if extended is not None:
        held = [m for m in measured if int(m[1]["repeat"]) > int(training_repeats)]
        if len(held) < 1:
            raise ValueError(f"the extended column needs held-out repeats (numbered above {training_repeats})")
        r_ext = float(extended[1]["road_resolution_mm"])
        base = _get(runs, ("trailer", r_ext, v, extended[1]["tyre_resolution"]))
        name = _num(r_ext)
        for k, row in enumerate(rows):
            w, ch = row["window"], row["channel"]
            for label, sim in ((f"road_{name}mm_heldout_pct", base), (f"extended_{name}mm_heldout_pct", extended)):
                row[label] = float(np.mean([_pair_errors(rep, sim, [ch], w, comp)[0][ch] for rep in held]))
        used.append(("extended model", extended[1]))
    unstable = "; ".join(sorted(set(_unstable(used))))
    df = pd.DataFrame(rows)
    df["n_repeats"] = len(measured)
    df["unstable_runs"] = unstable
    return df


def load_run_meta(meta_path) -> dict:
    """Read a run's metadata (JSON) and check it holds what the tables need.

    Raises
    ------
    InputError
        Naming the file and the missing or malformed field.
    """
    try:
        meta = json.loads(Path(meta_path).read_text())
    except (OSError, json.JSONDecodeError) as exc:
        raise InputError(meta_path, "file", f"not a readable run metadata JSON ({exc})") from exc
    if not isinstance(meta, dict):
        raise InputError(meta_path, "file", "run metadata must be a JSON object")
    for k in META_KEYS:
        if k not in meta:
            raise InputError(meta_path, k, "missing from the run metadata")
    wheels = meta["wheels"]
    if not isinstance(wheels, list) or not wheels:
        raise InputError(meta_path, "wheels", "must be a non-empty list of wheel names")
    if meta["measured_wheel"] not in wheels:
        raise InputError(meta_path, "measured_wheel", f"{meta['measured_wheel']!r} is not one of the wheels {wheels}")
    for i, seg in enumerate(meta["segments"]):
        for k in ("name", "x_start_m", "x_end_m", "surface"):
            if not isinstance(seg, dict) or k not in seg:
                raise InputError(meta_path, f"segments[{i}].{k}", "missing from the segment")
    return meta


def load_run(series_path, meta_path) -> tuple[pd.DataFrame, dict]:
    """Read a run's series (Parquet) and metadata (JSON) and check they hold what the tables need.

    Raises
    ------
    InputError
        Naming the file and the missing or malformed field.
    """
    meta = load_run_meta(meta_path)
    try:
        series = pd.read_parquet(series_path)
    except Exception as exc:  # pyarrow raises several unrelated types for a bad file
        raise InputError(series_path, "file", f"not a readable run series Parquet ({exc})") from exc
    per_wheel = WHEEL_COLUMNS + (() if meta["vehicle"] == MEASURED else ("in_contact",))
    required = [*SERIES_COLUMNS, *(f"{w}_{c}" for w in meta["wheels"] for c in per_wheel)]
    for c in required:
        if c not in series.columns:
            raise InputError(series_path, c, "column missing from the run series")
    d = series["distance_m"].to_numpy(dtype=np.float64)
    bad = np.flatnonzero(~np.isfinite(d[1:]) | ~np.isfinite(d[:-1]) | (np.diff(d) <= 0))
    if d.size < 2 or bad.size:
        where = f"at row {bad[0] + 1}" if bad.size else f"only {d.size} rows"
        raise InputError(series_path, "distance_m", f"must be finite and strictly increasing ({where})")
    return series, meta


def method_note(params: Mapping | None = None) -> str:
    """The Markdown note stating how a table's numbers were computed (Eq. 22, windows, distance step)."""
    p = compare_params({k: v for k, v in dict(params or {}).items() if k in DEFAULT_COMPARE_PARAMS})
    surfaces = ", ".join(map(str, p["paving_surfaces"]))
    return (
        "Percentage error by Eq. 22 of the thesis, "
        "sqrt(sum (x_exp - x_sim)^2 / sum x_exp^2) * 100, applied without mean removal, "
        "with the reference run (measurement or reference simulation) as x_exp. "
        f"Both signals are interpolated linearly onto a common distance grid of step {p['step_m'] * 1e3:g} mm. "
        f"Windows: 'whole' is the overlap of the two runs less {p['exclude_start_m']:g} m at the start (settling) "
        f"and {p['exclude_end_m']:g} m at the end; 'paving' spans the segments of surface {surfaces} "
        "within the whole window. "
        "Runs listed in unstable_runs were flagged unstable by the simulation and their numbers are suspect."
    )


def write_vehicle_table(df: pd.DataFrame, csv_path, md_path, title: str, notes: str = "",
                        *, params: Mapping | None = None) -> None:
    """Write a vehicle table as CSV and Markdown; the Markdown states the method before any extra ``notes``.

    ``params`` are the comparison parameters used (defaults: :data:`DEFAULT_COMPARE_PARAMS`).
    """
    text = method_note(params) + (f"\n\n{notes}" if notes else "")
    write_table(df, csv_path, md_path, title, text)


__all__ = ["CHANNELS", "DEFAULT_COMPARE_PARAMS", "DEFAULT_TABLE_PARAMS", "load_run", "load_run_meta", "method_note", "run_label",
           "speed_table", "table2_tyre_resolution", "table3_road_resolution", "table4_trailer_vs_measured",
           "table5_trailer_vs_1mm", "write_vehicle_table"]


def on_section(series: pd.DataFrame, segments, lead_m: float = 0.0) -> pd.DataFrame:
    """The part of a run over its section, from ``lead_m`` before the first segment
    to the end of the last one.

    A trailer run starts with a lead-in before the section (on the level extension
    of the road) to be at steady state when it arrives; that lead-in is not road
    the study measured, so the trailer's "whole" window is the section. With
    ``lead_m`` equal to the comparison's ``exclude_start_m`` the whole window then
    begins exactly at the section start.
    """
    start = min(float(_field_of(s, "x_start_m")) for s in segments) - float(lead_m)
    end = max(float(_field_of(s, "x_end_m")) for s in segments)
    d = series["distance_m"].to_numpy(dtype=np.float64)
    keep = (d >= start) & (d <= end)
    if np.count_nonzero(keep) < 2:
        raise ValueError(f"the run does not cover its section [{start:.4g}, {end:.4g}] m")
    return series[keep].reset_index(drop=True)


def _field_of(segment, name):
    return segment[name] if isinstance(segment, Mapping) else getattr(segment, name)


#: Columns of the run summary (:func:`run_summary`).
RUN_SUMMARY_COLUMNS = ("vehicle", "road_mm", "speed_kmh", "tyre_resolution", "stable", "message", "dt_s", "substeps",
                       "simulated_time_s", "wall_time_s", "real_time_factor", "no_contact_fraction",
                       "min_fz_N", "max_fz_N")


def run_summary(runs: Mapping) -> pd.DataFrame:
    """One row per simulation: stability, contact, time step and cost.

    ``no_contact_fraction`` is that of the measured wheel (steps without any element
    in contact); ``min_fz_N``/``max_fz_N`` its extreme loads.
    """
    rows = []
    for key in sorted(runs, key=lambda k: (k[0], float(k[1]), float(k[2]), k[3])):
        series, meta = runs[key]
        w = meta["measured_wheel"]
        nc = meta.get("no_contact_fraction", {})
        rows.append({
            "vehicle": key[0], "road_mm": float(key[1]), "speed_kmh": float(key[2]), "tyre_resolution": key[3],
            "stable": bool(meta["stable"]), "message": meta["message"], "dt_s": meta.get("dt_s"),
            "substeps": meta.get("substeps"), "simulated_time_s": meta.get("simulated_time_s"),
            "wall_time_s": meta.get("wall_time_s"), "real_time_factor": meta.get("real_time_factor"),
            "no_contact_fraction": nc.get(w) if isinstance(nc, dict) else nc,
            "min_fz_N": float(series[f"{w}_fz_N"].min()), "max_fz_N": float(series[f"{w}_fz_N"].max()),
        })
    return pd.DataFrame(rows, columns=list(RUN_SUMMARY_COLUMNS))


#: Titles of the study's vehicle tables (file stem -> Markdown title).
TITLES = {
    "table2_tyre_resolution": "Table 2: tyre resolution, quarter car at 5 km/h (half and double against standard)",
    "table3_quarter_car_road_resolution": "Table 3: road resolution, quarter car at 5 km/h (against the measured step)",
    "quarter_car_speed": "Speed study: quarter car, coarsest road against the measured step at each speed",
    "table4_trailer_sim_vs_experiment": "Table 4: trailer simulations against the measured wheel forces",
    "table5_trailer_sim_vs_1mm_sim": "Table 5: trailer simulations against the simulation on the measured step",
}
_NOTES = {
    "table4_trailer_sim_vs_experiment": "Each simulation is aligned on distance to each measured repeat by "
    "cross-correlation of Fz before Eq. 22; the trailer's whole window is its section (the lead-in is left out). "
    "When the macro diagnosis ran (docs/diagnosis.md), road_<r>mm_heldout_pct and extended_<r>mm_heldout_pct "
    "compare the baseline and the re-simulated extended model with the held-out repeats only: the extension "
    "was not fitted on them, but they also decided which causes to accept, so a fresh repeat is the unbiased "
    "check.",
    "table5_trailer_sim_vs_1mm_sim": "The trailer's whole window is its section (the lead-in is left out).",
}


def run_folders(paths) -> list[tuple[Path, Path]]:
    """``(series.parquet, run.json)`` of every run folder among ``paths`` (files in those folders)."""
    folders = sorted({Path(p).parent for p in paths})
    return [(f / "series.parquet", f / "run.json") for f in folders]


def load_study_runs(run_paths, measured_paths, lead_m: float) -> tuple[dict, list]:
    """Simulations keyed ``(vehicle, road_mm, speed_kmh, tyre)`` and the measured runs.

    Trailer and measured runs are cut to their section (:func:`on_section`) with ``lead_m``.
    """
    runs = {}
    for series_path, meta_path in run_folders(run_paths):
        series, meta = load_run(series_path, meta_path)
        if meta["vehicle"] == "trailer":
            series = on_section(series, meta["segments"], lead_m)
        key = (meta["vehicle"], float(meta["road_resolution_mm"]), float(meta["speed_kmh"]), meta["tyre_resolution"])
        runs[key] = (series, meta)
    measured = []
    for series_path, meta_path in run_folders(measured_paths):
        series, meta = load_run(series_path, meta_path)
        measured.append((on_section(series, meta["segments"], lead_m), meta))
    return runs, measured


def comparison_params(cfg: Mapping) -> dict:
    """Comparison parameters from ``config.vehicle.comparison`` (units of the config keys converted)."""
    return {"step_m": cfg["step_mm"] * 1e-3, "exclude_start_m": cfg["exclude_start_m"],
            "exclude_end_m": cfg["exclude_end_m"], "paving_surfaces": tuple(cfg["paving_surfaces"]),
            "max_shift_m": cfg["max_shift_mm"] * 1e-3}


def study_tables(runs: Mapping, measured: list, qc_roads, trailer_roads, study: Mapping, comparison: Mapping,
                 names, extended: tuple | None = None, training_repeats: int | None = None) -> dict:
    """The study's vehicle tables ``name -> (DataFrame, title, notes, comparison params used)``.

    ``qc_roads``/``trailer_roads`` are the road steps (mm) of each vehicle, measured step
    first; ``study`` is ``config.vehicle.study``; ``comparison`` the output of
    :func:`comparison_params`; ``names`` the tables wanted (keys of :data:`TITLES`);
    ``extended`` and ``training_repeats`` the diagnosis's extended run for Table 4
    (:func:`table4_trailer_vs_measured`).
    """
    qc = [float(r) for r in qc_roads]
    tr = [float(r) for r in trailer_roads]
    comp = dict(comparison)
    builders = {}
    if qc:
        qp = {**comp, "speed_kmh": 5.0, "reference_road_mm": qc[0], "roads_mm": tuple(qc[1:]),
              "tyre_roads_mm": tuple(float(r) for r in study["tyre_resolution_roads_mm"]),
              "speed_road_mm": qc[-1], "speeds_kmh": tuple(float(v) for v in study["quarter_car_speeds_kmh"])}
        builders["table2_tyre_resolution"] = (lambda: table2_tyre_resolution(runs, qp), comp)
        builders["table3_quarter_car_road_resolution"] = (lambda: table3_road_resolution(runs, qp), comp)
        builders["quarter_car_speed"] = (lambda: speed_table(runs, qp), comp)
    if tr:
        tp = {**comp, "speed_kmh": float(study["trailer_speed_kmh"]), "reference_road_mm": tr[0],
              "roads_mm": tuple(tr[1:]), "all_roads_mm": tuple(tr)}
        builders["table5_trailer_sim_vs_1mm_sim"] = (lambda: table5_trailer_vs_1mm(runs, tp), comp)
        builders["table4_trailer_sim_vs_experiment"] = (lambda: table4_trailer_vs_measured(runs, measured, tp, extended,
                                                                                           training_repeats),
                                                        {**comp, "align": True})
    unknown = [n for n in names if n not in builders]
    if unknown:
        raise ValueError(f"tables {unknown} cannot be built from these runs (available: {sorted(builders)})")
    return {n: (builders[n][0](), TITLES[n], _NOTES.get(n, ""), builders[n][1]) for n in names}
