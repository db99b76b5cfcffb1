"""Score the diagnosis against the generated campaign's hidden effects (validation only).

On a generated campaign the measured world's effects are known
(``truth/effects.yaml``): this module says, for each hidden effect, whether
the diagnosis named it, with which parameter against the true one, and, for
each named cause, whether anything was hidden behind it (a named cause with
nothing hidden behind it is a *false claim*). A hidden effect the diagnosis did
not name is *not observable* when its candidate, at every edge of its credible
range, moves no held-out error by the smallest gain worth a claim (the runs
cannot show it, whatever its size), and *missed* otherwise. Some differences between the
virtual world and the pipeline's models are not configured effects but part
of the world's construction (:data:`INHERENT`): the bench's friction truth is
computed on a surface finer than the laser resolves, so texture below the
scan's resolution is always there.

A difference the pipeline's own road makes is scored as a hidden effect too,
measured from the truth (:func:`cross_slope_differences`): the stereo road's
modelled ramps take the cross slope of the block edges they were built from,
so on a measured campaign they lean across where the true ramps are level; a
``ramp_cross_slope`` row then holds that difference (with any configured
lean added), the diagnosis's cross slope its finding.

Only the validation rule and tests call this; the diagnosis never reads truth.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence

import numpy as np
import pandas as pd
from roadtex.errors import InputError
from roadtex.surface.grid import RoadGrid, load_npz
from roadtex.tables.vehicle_tables import load_run_meta
from roadtex.validation.stereo import height_sampler

__all__ = ["COLUMNS", "INHERENT", "MIN_ROAD_CROSS_SLOPE_MM_PER_M", "NAMING", "SIZE_ONLY", "cross_slope_differences",
           "road_differences", "score_diagnosis"]

#: Effect -> (stage, candidate name or a prefix ending in "[", true parameter key, found parameter key).
NAMING = {
    "ramp_unevenness": ("macro", "segment_profile[", "rms_mm", "rms_mm"),
    "ramp_friction": ("macro", "surface_friction[", "mu", "mu"),
    "ramp_cross_slope": ("macro", "segment_cross_slope[", "rms_mm_per_m", "rms_mm_per_m"),
    "wft_gain": ("macro", "sensor_gain", "gain", "gain"),
    "wft_crosstalk": ("macro", "crosstalk[", "coefficient", "coefficient"),
    "wft_lag": ("macro", "sensor_lag", "lag_s", "lag_s"),
    "tyre_calibration": ("macro", "baseline_refit", "stiffness_factor", None),
    "tyre_enveloping": ("macro", "tyre_enveloping", "bending_factor", "factor"),
    "axle_mode": ("macro", "axle_mode", "frequency_Hz", "frequency_Hz"),
    "tyre_runout": ("macro", "wheel_runout", "order1_mm", "order1_mm"),
    "rubber_warmup": ("micro", "rubber_warmup", "length_mm", "warmup_length_mm"),
    "rubber_tg": ("micro", "flash_temperature", "tg_C", "tg_C"),
    "adhesion": ("micro", "adhesion", "mu", "adhesion_mu"),
    "partial_contact": ("micro", "partial_contact", "edge_drop_mm", "edge_drop_mm"),
}
#: Effects whose diagnosis finds the size only (a tilt of either edge gives the same friction residual),
#: unless the verdict says where its sign came from (``params["sign_from"]``: the force table's centre of
#: pressure).
SIZE_ONLY = {"partial_contact"}
#: Causes the virtual world always has, whatever its configured effects (see the module notes).
INHERENT = {"fine_texture": "the bench's friction truth is computed on a surface finer than the laser resolves",
            "rubber_warmup": "the tread heats along every run (flash heating) while the estimate takes the after "
                             "frame's temperature throughout"}
#: A road's modelled segments leaning across by less than this (rms over the segments) against the truth
#: are not scored as a hidden cross slope: the diagnosis could not be blamed for missing it.
MIN_ROAD_CROSS_SLOPE_MM_PER_M = 2.0
#: Columns of :func:`score_diagnosis`.
COLUMNS = ("stage", "channel", "effect", "candidate", "verdict", "round", "true_value", "found_value", "note")


def _matches(name: str, candidate: str) -> bool:
    return name.startswith(candidate) if candidate.endswith("[") else name == candidate


def _found(verdict: Mapping, key: str | None):
    if key is None:
        return None
    for source in (verdict.get("physical") or {}, verdict.get("params") or {}):
        if key in source and isinstance(source[key], (int, float)):
            return float(source[key])
    return None


def _accepted(reports: Mapping[str, Mapping | None]) -> list[tuple[str, str, dict]]:
    """``(stage, channel, verdict)`` of every accepted cause of the reports present."""
    out = []
    macro = reports.get("macro")
    if macro:
        for channel, res in macro["channels"].items():
            out += [("macro", channel, v) for v in res["accepted"]]
    micro = reports.get("micro")
    if micro:
        out += [("micro", "mu", v) for v in micro["accepted"]]
    return out


def _scored(reports: Mapping[str, Mapping | None], stage: str, candidate: str) -> list[dict]:
    """Every verdict of a candidate (name or prefix) in a stage's rounds, over channels."""
    rep = reports.get(stage)
    if not rep:
        return []
    rounds = ([v for res in rep["channels"].values() for v in res.get("rounds", [])] if stage == "macro"
              else list(rep.get("rounds", [])))
    return [v for v in rounds if not v.get("baseline") and _matches(v["name"], candidate)]


def _unobservable(verdicts: list[dict]) -> str | None:
    """The note for a missed effect whose candidate the runs cannot show, or None.

    Only when every verdict of the candidate was assessed and none could move the held-out error by
    the smallest gain worth a claim: then the runs, not the diagnosis, missed it.
    """
    if not verdicts or any(v.get("observable") is not False for v in verdicts):
        return None
    reach = max(float(v["reach_pct"]) for v in verdicts)
    return (f"not observable in these runs: across its credible range the candidate moves the held-out error "
            f"by at most {reach:.2g} points")


def _slopes_note(effect: Mapping, verdict: Mapping) -> str | None:
    """Each fitted segment's slope against the true one, mm per m (the rms alone hides a sign)."""
    found = (verdict.get("physical") or {}).get("slopes_mm_per_m") or {}
    true = effect.get("slopes_mm_per_m") or {k: float(effect["slope_mm_per_m"]) for k in found}
    if not found:
        return None
    parts = [f"{k} {v:.3g} (true {true[k]:.3g})" if k in true else f"{k} {v:.3g}" for k, v in found.items()]
    wrong = [k for k, v in found.items() if k in true and v * true[k] < 0]
    return "slopes: " + ", ".join(parts) + (f"; the sign is wrong on {', '.join(wrong)}" if wrong else "")


def cross_slope_differences(true_grid: RoadGrid, model_grid: RoadGrid, segments: Sequence[Mapping],
                            surfaces: Sequence[str], track_y_m: float, half_band_m: float = 0.1,
                            model_tilt_y: float = 0.0) -> dict[str, float]:
    """The cross slope the model's road lacks on each segment of ``surfaces``, mm per m.

    Truth minus model over the band ``|y - track_y_m| <= half_band_m`` (the
    tread's width about its track: a modelled plate is not planar across, its
    lanes take the levels of the sett tops they meet, so the slope depends on
    the band), the slope across fitted row by row with each row's own level
    and pooled over the segment's rows. ``model_tilt_y``:
    the cross slope the run removed when it levelled the road on its floors
    (``run.json`` ``levelling.slope_y``).
    """
    out = {}
    truth_height = height_sampler(true_grid)
    cols = np.abs(model_grid.y - float(track_y_m)) <= float(half_band_m)
    y = model_grid.y[cols]
    for seg in segments:
        if seg["surface"] not in set(surfaces):
            continue
        rows = (model_grid.x >= float(seg["x_start_m"])) & (model_grid.x < float(seg["x_end_m"]))
        if rows.sum() < 2 or cols.sum() < 3:
            continue
        X, Y = np.meshgrid(model_grid.x[rows], y, indexing="ij")
        d = truth_height(X, Y) - (model_grid.z[rows][:, cols] - float(model_tilt_y) * Y)
        ok = np.isfinite(d)
        num = den = 0.0
        for drow, okrow, yrow in zip(d, ok, Y):
            if okrow.sum() < 3:
                continue
            yc = yrow[okrow] - yrow[okrow].mean()
            num += float(yc @ (drow[okrow] - drow[okrow].mean()))
            den += float(yc @ yc)
        if den > 0:
            out[seg["name"]] = num / den * 1e3
    return out


def road_differences(truth_path, grid_path, meta_path, report: Mapping, surfaces: Sequence[str],
                     half_band_m: float) -> dict:
    """``{"ramp_cross_slope": segment -> mm per m}`` for :func:`score_diagnosis`, from the files.

    ``truth_path``: the section's true surface (``truth/surfaces/<section>.npz``);
    ``grid_path``: the road grid the diagnosed run drove; ``meta_path``:
    that run's ``run.json`` (its track, segments and levelling);
    ``report``: the macro diagnosis report (its uncovered segments are left
    out: the diagnosis could not fit them).

    Raises
    ------
    InputError
        For a file that is not what it should be, naming it and the field.
    """
    meta = load_run_meta(meta_path)
    track = meta.get("track_y_m")
    if not isinstance(track, (int, float)):
        raise InputError(meta_path, "track_y_m", f"the run's lateral track in m, got {track!r}")
    tilt = (meta.get("levelling") or {}).get("slope_y", 0.0)
    uncovered = set(report.get("uncovered_segments") or [])
    fitted = [s for s in meta["segments"] if s["name"] not in uncovered]
    return {"ramp_cross_slope": cross_slope_differences(load_npz(truth_path), load_npz(grid_path), fitted, surfaces,
                                                        float(track), half_band_m, model_tilt_y=float(tilt))}


def _with_road(effects: Mapping, road: Mapping | None) -> dict:
    """The macro effects with the road's own cross-slope difference folded into ``ramp_cross_slope``
    (a configured lean alone: its size, ``|slope_mm_per_m|``, as the rms)."""
    out = {k: list(v or []) for k, v in effects.items()}
    out["macro"] = [{**e, "rms_mm_per_m": abs(float(e["slope_mm_per_m"]))}
                    if e.get("name") == "ramp_cross_slope" and "rms_mm_per_m" not in e else e
                    for e in out.get("macro", [])]
    slopes = dict((road or {}).get("ramp_cross_slope") or {})
    if not slopes:
        return out
    macro = out.setdefault("macro", [])
    configured = next((e for e in macro if e.get("name") == "ramp_cross_slope"), None)
    extra = float(configured["slope_mm_per_m"]) if configured else 0.0
    total = {k: v + extra for k, v in slopes.items()}
    rms = math.sqrt(sum(v * v for v in total.values()) / len(total))
    if configured is None and rms < MIN_ROAD_CROSS_SLOPE_MM_PER_M:
        return out
    entry = {"name": "ramp_cross_slope", "rms_mm_per_m": rms, "slopes_mm_per_m": total,
             "origin": "the road's modelled ramps against the true ones" + (" plus the configured lean"
                                                                            if configured else "")}
    out["macro"] = [e for e in macro if e is not configured] + [entry]
    return out


def score_diagnosis(effects: Mapping, reports: Mapping[str, Mapping | None],
                    road: Mapping | None = None) -> pd.DataFrame:
    """One row per hidden effect and per named cause (see the module notes).

    Parameters
    ----------
    effects : mapping
        ``truth/effects.yaml``: ``macro`` and ``micro`` lists of effect entries.
    reports : mapping
        ``"macro"`` and ``"micro"`` diagnosis reports (``None`` for a stage
        that did not run: its effects are ``not diagnosed``).
    road : mapping, optional
        Differences of the pipeline's road from the truth: ``ramp_cross_slope``,
        segment -> mm per m (:func:`cross_slope_differences`). With an rms
        of at least :data:`MIN_ROAD_CROSS_SLOPE_MM_PER_M` (or a configured
        ``ramp_cross_slope``, to which it is added) it is a hidden cross slope.
    """
    effects = _with_road(effects, road)
    accepted = _accepted(reports)
    rows, explained = [], set()
    for stage in ("macro", "micro"):
        for e in effects.get(stage) or []:
            name = e["name"]
            if name not in NAMING:
                rows.append({"stage": stage, "effect": name, "verdict": "no candidate",
                             "note": "the diagnosis has no candidate for this effect"})
                continue
            _, candidate, true_key, found_key = NAMING[name]
            if reports.get(stage) is None:
                rows.append({"stage": stage, "effect": name, "candidate": candidate.rstrip("["),
                             "verdict": "not diagnosed", "true_value": e.get(true_key)})
                continue
            hits = [(i, ch, v) for i, (st, ch, v) in enumerate(accepted) if st == stage and _matches(v["name"], candidate)]
            if not hits:
                note = _unobservable(_scored(reports, stage, candidate))
                rows.append({"stage": stage, "effect": name, "candidate": candidate.rstrip("["),
                             "verdict": "missed" if note is None else "not observable",
                             "true_value": e.get(true_key), "note": note})
                continue
            for i, ch, v in hits:
                explained.add(i)
                true = e.get(true_key)
                note = None
                signed = bool((v.get("params") or {}).get("sign_from"))
                if name in SIZE_ONLY and isinstance(true, (int, float)) and not signed:
                    true, note = abs(true), "size only: the residual does not tell which edge"
                elif name in SIZE_ONLY and signed:
                    note = f"sign from the {v['params']['sign_from']}"
                if name == "ramp_cross_slope":
                    note = _slopes_note(e, v)
                rows.append({"stage": stage, "channel": ch, "effect": name, "candidate": v["name"],
                             "verdict": "found", "round": v["round"], "true_value": true,
                             "found_value": _found(v, found_key), "note": note})
    for i, (stage, ch, v) in enumerate(accepted):
        if i in explained:
            continue
        if v["name"] == "baseline_refit":
            verdict, note = "re-fit", "mis-calibration of the model's own parameters (not a named cause)"
        elif v["name"] in INHERENT:
            verdict, note = "inherent", INHERENT[v["name"]]
        else:
            verdict, note = "false claim", "nothing of this kind was hidden in the measured world"
        rows.append({"stage": stage, "channel": ch, "candidate": v["name"], "verdict": verdict, "round": v["round"],
                     "note": note})
    return pd.DataFrame(rows, columns=list(COLUMNS))
