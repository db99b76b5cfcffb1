"""The claims scorecard: the thesis's quantitative conclusions against this study's tables.

Each :class:`Claim` is one conclusion of the thesis (its abstract, sections
2.3 and 4.1-4.3), read as a metric on the tables that carry it. For every
claim the scorecard gives the thesis's value as its text states it, the
same metric on the thesis's own tables (``../shared/thesis/tables/``, when
present: the thesis's text and tables do not always agree, and the scorecard
says so), ours on this study's tables, whether ours satisfies the claim and,
where not, the reason this study gives (the docs section that measures it).

The thesis's values are a reference to compare with, never a target: no
number of ours is set from them.
"""

from __future__ import annotations

import dataclasses
import math
import re
from collections.abc import Callable, Mapping
from pathlib import Path

import numpy as np
import pandas as pd

__all__ = ["CLAIMS", "CLAIMS_NOTE", "CLAIMS_TITLE", "COLUMNS", "Claim", "read_thesis_tables", "scorecard",
           "thesis_files"]

CLAIMS_TITLE = "Claims scorecard: the thesis's conclusions against this study"
CLAIMS_NOTE = (
    "One row per quantitative conclusion of the thesis (its abstract, sections 2.3 and 4.1-4.3). thesis_stated: "
    "the value as its text states it; thesis_tables: the same metric on the thesis's own Tables 2-9 "
    "(../shared/thesis/tables, config claims.thesis_tables_dir; empty where not found), flagged where its own "
    "table does not satisfy its statement; ours: the metric on this study's tables; agree: whether ours "
    "satisfies the statement (empty: the stage that carries it did not run); reason: this study's explanation "
    "where it does not, with the docs section that measures it. The thesis's numbers are a reference, never a "
    "target: nothing of ours is set from them."
)

#: Columns of :func:`scorecard`.
COLUMNS = ("claim", "statement", "source", "metric", "thesis_stated", "thesis_tables", "ours", "agree", "detail",
           "reason")
FORCES = ("Fx", "Fy", "Fz")
CHANNELS = ("Fx", "Fy", "Fz", "Mx", "My", "Mz")
#: The thesis's tables by the names of ours (``../shared/thesis/tables/<file>``).
THESIS_FILES = {"table2_tyre_resolution": "table2_tyre_resolution.csv",
                "table3_quarter_car_road_resolution": "table3_quarter_car_road_resolution.csv",
                "table4_trailer_sim_vs_experiment": "table4_trailer_sim_vs_experiment.csv",
                "table5_trailer_sim_vs_1mm_sim": "table5_trailer_sim_vs_1mm_sim.csv",
                "table6_concrete_displacement": "table6_concrete_friction_error.csv",
                "table7_concrete_resolution": "table7_concrete_resolution.csv",
                "table8_paving_displacement": "table8_paving_friction_error.csv",
                "table9_paving_resolution": "table9_paving_resolution.csv"}


class _Missing(Exception):
    """The study is too small for the metric: a table of a stage that did not run, or too few levels."""


_LEVEL = {"road_": re.compile(r"^road_([0-9.]+)mm_pct$"), "res_": re.compile(r"^res_([0-9.]+)mm_pct$"),
          "speed_": re.compile(r"^speed_([0-9.]+)kmh_pct$"), "disp": re.compile(r"^disp([0-9.]+)_estimation_pct$")}
#: The thesis's quarter car became unstable above this speed (its section 2.1); the speed claim holds below it.
STABLE_SPEED_KMH = 40.0
#: The Eq. 22 error of a channel is "of the order of the claim" within this many points (ties, rounding).
_TIE_POINTS = 0.5


def _table(tables: Mapping, name: str) -> pd.DataFrame:
    if tables is None or name not in tables:
        raise _Missing(f"no {name}")
    return tables[name]


def _require(df: pd.DataFrame, name: str, columns) -> None:
    missing = [c for c in columns if c not in df.columns]
    if missing:
        raise ValueError(f"{name}: no column {missing[0]!r} (expected {list(columns)})")


def _whole(df: pd.DataFrame, name: str, channels) -> pd.DataFrame:
    """Rows of the whole window (our tables) or all rows (the thesis's), for ``channels``, indexed by channel."""
    _require(df, name, ["channel"])
    if "window" in df.columns:
        df = df[df["window"] == "whole"]
    df = df[df["channel"].isin(channels)]
    if df.empty:
        raise ValueError(f"{name}: no rows of the channels {list(channels)}")
    return df


def _levels(df: pd.DataFrame, name: str, kind: str, at_least: int = 1) -> list[tuple[float, str]]:
    """``(level, column)`` of the table's levels of ``kind`` (road step, scan step, speed, displacement), sorted."""
    found = sorted((float(m.group(1)), c) for c in df.columns if (m := _LEVEL[kind].match(c)))
    if not found:
        raise ValueError(f"{name}: no {kind}<level> columns")
    if len(found) < at_least:
        raise _Missing(f"{name} has fewer than {at_least} levels of {kind.rstrip('_')}")
    for _, c in found:
        values = pd.to_numeric(df[c], errors="coerce")
        if values.isna().all():
            raise ValueError(f"{name}: column {c!r} holds no number")
    return found


def _failing(series: pd.Series, threshold: float) -> str:
    bad = series[series >= threshold]
    return ", ".join(f"{k} {v:.3g}" for k, v in bad.sort_values(ascending=False).items()) or "none"


def _unstable(df: pd.DataFrame) -> str:
    if "unstable_runs" not in df.columns:
        return ""
    runs = df["unstable_runs"].dropna().astype(str)
    runs = runs[runs.str.strip() != ""]
    return f"; unstable runs: {', '.join(sorted(set(runs)))}" if len(runs) else ""


# --- metrics: (tables) -> (value, detail[, holds]) ---------------------------------------------


def speed_change_of_force_errors(tables):
    name = "quarter_car_speed"
    df = _whole(_table(tables, name), name, FORCES).set_index("channel")
    levels = [(v, c) for v, c in _levels(df, name, "speed_") if v <= STABLE_SPEED_KMH]
    if len(levels) < 2:
        raise _Missing(f"fewer than two speeds up to {STABLE_SPEED_KMH:g} km/h")
    cols = [c for _, c in levels]
    spread = df[cols].max(axis=1) - df[cols].min(axis=1)
    return (float(spread.max()), f"change over {' / '.join(f'{v:g}' for v, _ in levels)} km/h (up to the "
            f"thesis's {STABLE_SPEED_KMH:g} km/h stability limit): {_failing(spread, 5.0)} at or over 5"
            + _unstable(_table(tables, name)))


def tyre_resolution_force_errors(tables):
    name = "table2_tyre_resolution"
    df = _whole(_table(tables, name), name, FORCES)
    _require(df, name, ["tyre_resolution"])
    cols = [c for _, c in _levels(df, name, "road_")]
    long = df.melt(id_vars=["channel", "tyre_resolution"], value_vars=cols)
    long["key"] = long["channel"] + " " + long["tyre_resolution"] + " " + long["variable"].str[5:-4]
    series = long.set_index("key")["value"].astype(float)
    return float(series.max()), f"at or over 5: {_failing(series, 5.0)}" + _unstable(df)


def fz_growth(tables):
    name = "table3_quarter_car_road_resolution"
    df = _whole(_table(tables, name), name, FORCES).set_index("channel")
    levels = _levels(df, name, "road_", at_least=2)
    first, last = levels[0][1], levels[-1][1]
    if "Fz" not in df.index:
        raise ValueError(f"{name}: no Fz row")
    rise = (df[last] - df[first]).astype(float)
    fz = df.loc["Fz", [c for _, c in levels]].to_numpy(dtype=float)
    grows = bool(np.all(np.diff(fz) > 0))
    largest = bool(rise["Fz"] >= rise.max() - _TIE_POINTS)
    significant = bool(fz[-1] >= 10.0)  # the thesis calls its 22 % significant and 7-10 % small
    detail = (f"Fz {' / '.join(f'{v:.3g}' for v in fz)} % at {' / '.join(f'{v:g}' for v, _ in levels)} mm "
              f"({'grows' if grows else 'does not grow'}); rise {levels[0][0]:g} -> {levels[-1][0]:g} mm: "
              + ", ".join(f"{k} {v:+.3g}" for k, v in rise.items()))
    return f"{fz[0]:.3g} -> {fz[-1]:.3g}", detail, grows and largest and significant


def qc_errors_at_10mm(tables):
    name = "table3_quarter_car_road_resolution"
    df = _whole(_table(tables, name), name, CHANNELS).set_index("channel")
    col = next((c for v, c in _levels(df, name, "road_") if math.isclose(v, 10.0)), None)
    if col is None:
        raise _Missing("no 10 mm road")
    values = df[col].astype(float)
    return float(values.max()), f"at or over 10: {_failing(values, 10.0)}"


def trailer_change_with_resolution(tables):
    name = "table4_trailer_sim_vs_experiment"
    df = _whole(_table(tables, name), name, CHANNELS).set_index("channel")
    levels = _levels(df, name, "road_", at_least=2)
    cols = [c for _, c in levels]
    spread = (df[cols].max(axis=1) - df[cols].min(axis=1)).astype(float)
    return (float(spread.max()), f"change over {' / '.join(f'{v:g}' for v, _ in levels)} mm, at or over 5: "
            f"{_failing(spread, 5.0)}")


def trailer_1mm_equals_5mm(tables):
    name = "table4_trailer_sim_vs_experiment"
    df = _whole(_table(tables, name), name, CHANNELS).set_index("channel")
    cols = {v: c for v, c in _levels(df, name, "road_")}
    if 1.0 not in cols or 5.0 not in cols:
        raise _Missing("no 1 and 5 mm roads")
    diff = (df[cols[5.0]] - df[cols[1.0]]).abs().astype(float)
    others = diff.drop(index="Mz", errors="ignore")
    return (float(others.max()), f"|5 mm - 1 mm|: {', '.join(f'{k} {v:.2g}' for k, v in diff.items())}",
            bool(others.max() < 1.0 + _TIE_POINTS))


def trailer_vs_1mm(tables):
    name = "table5_trailer_sim_vs_1mm_sim"
    df = _whole(_table(tables, name), name, CHANNELS).set_index("channel")
    v, col = _levels(df, name, "road_")[-1]
    values = df[col].astype(float)
    return float(values.max()), f"at {v:g} mm, at or over 10: {_failing(values, 10.0)}"


def _displacement_means(tables, name):
    df = _table(tables, name)
    levels = _levels(df, name, "disp", at_least=2)
    return [(d, float(pd.to_numeric(df[c], errors="coerce").mean())) for d, c in levels]


def _falls(tables, name):
    means = _displacement_means(tables, name)
    ok = bool(np.all(np.diff([m for _, m in means]) < 0))
    return (("falls" if ok else "does not fall"),
            f"{' / '.join(f'{m:.3g}' for _, m in means)} % at {' / '.join(f'{d:g}' for d, _ in means)} mm "
            "(means over the speeds)", ok)


def concrete_error_falls_with_displacement(tables):
    return _falls(tables, "table6_concrete_displacement")


def paving_error_falls_with_displacement(tables):
    return _falls(tables, "table8_paving_displacement")


def friction_speed_effect(tables):
    parts, worst = [], 0.0
    for name in ("table6_concrete_displacement", "table8_paving_displacement"):
        try:
            df = _table(tables, name)
        except _Missing:
            continue
        for d, c in _levels(df, name, "disp"):
            values = pd.to_numeric(df[c], errors="coerce")
            change = float(values.max() - values.min())
            worst = max(worst, change)
            parts.append(f"{name.split('_')[1]} {d:g} mm {change:.3g}")
    if not parts:
        raise _Missing("no friction tables")
    return worst, "range of the estimation error over the speeds, points: " + ", ".join(parts)


def concrete_estimate_vs_experiment(tables):
    name = "table6_concrete_displacement"
    df = _table(tables, name)
    d, col = _levels(df, name, "disp")[-1]
    exp = f"disp{col[4:].split('_')[0]}_experimental_pct"
    _require(df, name, [exp])
    gap = (pd.to_numeric(df[col], errors="coerce") - pd.to_numeric(df[exp], errors="coerce")).abs()
    return float(gap.mean()), f"mean |estimation - experimental| at {d:g} mm over the speeds (max {gap.max():.3g})"


def _limit(tables, name, limit_mm):
    """The scan step before the largest rise of the mean error over the speeds (the thesis's limits read so
    on its own tables), with the literal reading (mean error at the limit) in the detail."""
    df = _table(tables, name)
    levels = _levels(df, name, "res_", at_least=3)
    means = [(r, float(pd.to_numeric(df[c], errors="coerce").mean())) for r, c in levels]
    steps = np.diff([m for _, m in means])
    k = int(np.argmax(steps))
    before = means[k][0] if steps[k] > 0 else None
    at = next((m for r, m in means if math.isclose(r, limit_mm, rel_tol=1e-6)), float("nan"))
    detail = (f"mean error {' / '.join(f'{m:.3g}' for _, m in means)} % at "
              f"{' / '.join(f'{r:g}' for r, _ in means)} mm; largest rise "
              + ("none (the error never rises)" if before is None else f"after {before:g} mm ({steps[k]:+.3g})")
              + f"; at {limit_mm:g} mm {at:.3g} % (under 10: {'yes' if at < 10 else 'no'})")
    value = "no rise" if before is None else f"{before:g} mm"
    return value, detail, before is not None and math.isclose(before, limit_mm, rel_tol=1e-6)


def concrete_sampling(tables):
    return _limit(tables, "table7_concrete_resolution", 0.216)


def paving_sampling(tables):
    return _limit(tables, "table9_paving_resolution", 0.144)


def concrete_estimate_error(tables):
    name = "table6_concrete_displacement"
    df = _table(tables, name)
    d, col = _levels(df, name, "disp")[-1]
    return float(pd.to_numeric(df[col], errors="coerce").mean()), f"{col} mean over the speeds ({d:g} mm)"


def flash_rise_by_surface(tables):
    name = "temperatures"
    df = _table(tables, name)
    _require(df, name, ["surface", "rise_K"])
    means = df.groupby("surface")["rise_K"].mean()
    if not {"concrete", "paving"} <= set(means.index):
        raise _Missing("no concrete and paving runs")
    return (f"{means['concrete']:.3g} vs {means['paving']:.3g} K",
            "mean rise over the runs (after minus before frame): " + ", ".join(
                f"{k} {v:.3g} K (max {df[df['surface'] == k]['rise_K'].max():.3g})" for k, v in means.items()),
            bool(means["concrete"] > means["paving"]))


def quarter_car_stability(tables):
    name = "vehicle_runs"
    df = _table(tables, name)
    _require(df, name, ["vehicle", "speed_kmh", "stable", "no_contact_fraction"])
    qc = df[df["vehicle"] == "quarter_car"]
    fast, slow = qc[qc["speed_kmh"] > STABLE_SPEED_KMH], qc[qc["speed_kmh"] <= STABLE_SPEED_KMH]
    if fast.empty or slow.empty:
        raise _Missing(f"no quarter-car runs on both sides of {STABLE_SPEED_KMH:g} km/h")

    def lost(rows):
        return (~rows["stable"].astype(bool)) | (rows["no_contact_fraction"].astype(float) > 0)

    n_fast, n_slow = int(lost(fast).sum()), int(lost(slow).sum())
    detail = (f"runs losing contact or unstable: {n_fast} of {len(fast)} above {STABLE_SPEED_KMH:g} km/h "
              f"(largest contact loss {fast['no_contact_fraction'].max():.3g} of the steps), {n_slow} of {len(slow)} "
              "at or below")
    return f"{n_fast} / {n_slow}", detail, n_fast > 0 and n_slow == 0


#: The thesis's own method, whose estimate its section 4.3 says rises with the displacement.
THESIS_ESTIMATE = "mu_klueppel_zener_mean"


def estimate_rises_with_displacement(tables):
    name = "friction_conditions"
    df = _table(tables, name)
    _require(df, name, ["surface", "displacement_mm", "resolution_mm", THESIS_ESTIMATE])
    native = df[df["resolution_mm"] == df.groupby("surface")["resolution_mm"].transform("min")]
    parts, ok, n = [], True, 0
    for surface, g in native.groupby("surface"):
        means = g.groupby("displacement_mm")[THESIS_ESTIMATE].mean()
        if len(means) < 2:
            continue
        n += 1
        ok &= bool(np.all(np.diff(means.to_numpy()) > 0))
        parts.append(f"{surface} " + " / ".join(f"{v:.3g}" for v in means) + " at "
                     + " / ".join(f"{d:g}" for d in means.index) + " mm")
    if n == 0:
        raise _Missing("no surface with two displacements")
    return ("rises" if ok else "does not rise"), "Klueppel-Zener estimate, mean over the speeds: " + "; ".join(parts), ok


@dataclasses.dataclass(frozen=True)
class Claim:
    """One conclusion of the thesis and how it is read on the tables.

    ``metric(tables)`` returns ``(value, detail)`` and the claim holds when
    ``value < threshold``, or ``(value, detail, holds)`` for claims that are
    no single threshold. ``reason`` is this study's explanation when ours
    does not hold: the cause and the docs section that measures it (the
    numbers are in ``detail``, computed from the tables).
    """

    id: str
    statement: str
    source: str
    metric_text: str
    thesis_stated: str
    metric: Callable
    reason: str
    threshold: float | None = None

    def evaluate(self, tables) -> tuple:
        """``(value, detail, holds)``; value None with the reason when the study is too small for it."""
        try:
            out = self.metric(tables)
        except _Missing as err:
            return None, f"not available: {err}", None
        if len(out) == 3:
            return out
        value, detail = out
        holds = None if self.threshold is None or value is None or not math.isfinite(value) \
            else bool(value < self.threshold)
        return value, detail, holds


_VEHICLE_FORM = ("Eq. 22 keeps the mean, so near-zero-mean channels (the quarter car's Fy from the setts' lateral "
                 "slopes under the element footprint, My from rolling resistance) score their shape, and Fz, which "
                 "carries the static load, scores small (docs/vehicle.md, 'What differs, and why')")
_FRICTION_REF = ("the friction tables' references and estimator are the thesis's (Table 6 against mu = 1; the "
                 "Klueppel estimate with the configured rubber) while the virtual bench's friction is hysteresis "
                 "only, and the rubber from the 5-70 rad/s loop is the stage's largest uncertainty "
                 "(docs/friction.md, 'What this shows')")

CLAIMS = (
    Claim("qc_speed", "Speed has little to no effect: the quarter car's tyre forces on the 15 mm road against "
          "the 1 mm road change by under 5 % with speed, below the speed where it becomes unstable",
          "sec. 4.1, 2.3; abstract", "largest change of Fx, Fy, Fz's Eq. 22 error (15 vs 1 mm) across the speeds up "
          "to 40 km/h, points", "< 5", speed_change_of_force_errors,
          "the channels listed change with speed by more; what drives each is not measured separately "
          "(docs/vehicle.md, speed study row)", threshold=5.0),
    Claim("tyre_resolution", "Halving or doubling the tyre resolution changes the forces by under 5 % (Table 2: "
          "at most 4 %)", "sec. 4.1; Table 2", "largest Eq. 22 error of Fx, Fy, Fz against the standard tyre, %",
          "< 5", tyre_resolution_force_errors,
          "our tyre's footprint width is the strip pitch, so the resolution changes what the element averages; "
          + _VEHICLE_FORM, threshold=5.0),
    Claim("fz_growth", "The quarter car's normal force error grows most with the road step, significantly: 5 % at "
          "5 mm to 22 % at 15 mm", "sec. 4.1; Table 3", "Fz's Eq. 22 error from the finest to the coarsest road "
          "against 1 mm; grows, has the largest rise of the forces (within 0.5 points) and reaches 10 %",
          "5 -> 22, largest rise", fz_growth, _VEHICLE_FORM),
    Claim("qc_10mm", "A 10 mm road keeps the quarter car's errors under 10 %", "sec. 4.1, 4.3; abstract",
          "largest Eq. 22 error of any channel on the 10 mm road against 1 mm, %", "< 10", qc_errors_at_10mm,
          _VEHICLE_FORM, threshold=10.0),
    Claim("trailer_resolution", "The trailer against the measurement changes by under about 2-5 % with the road "
          "resolution", "sec. 4.1; abstract; Table 4", "largest change of a channel's Eq. 22 error over the road "
          "resolutions, points", "< 5 (2 in Table 4)", trailer_change_with_resolution,
          "the channels listed change more; near-zero-mean channels score their shape (docs/vehicle.md, Table 4)",
          threshold=5.0),
    Claim("trailer_1mm_5mm", "The 1 mm and 5 mm roads give the trailer the same results against the measurement, "
          "but for Mz (1 %)", "sec. 4.1; Table 4", "largest |5 mm - 1 mm| of the Eq. 22 errors but Mz, points",
          "0 (Mz 1)", trailer_1mm_equals_5mm,
          "see the channels in the detail: near-zero-mean channels score their shape (docs/vehicle.md)"),
    Claim("trailer_vs_1mm", "Against the 1 mm simulation the trailer's errors stay under 10 % (Table 5: Mz 12 %)",
          "abstract; sec. 4.1; Table 5", "largest Eq. 22 error of any channel at the coarsest road, %", "< 10",
          trailer_vs_1mm, _VEHICLE_FORM, threshold=10.0),
    Claim("concrete_displacement", "On the flat concrete the friction estimate's error falls as the vertical "
          "displacement grows", "sec. 4.2; Table 6", "mean estimation error over the speeds per displacement",
          "falls", concrete_error_falls_with_displacement,
          "our estimate falls with displacement (the pressure rises faster than the GW penetration), and against "
          "Table 6's mu = 1 its error is not monotone; " + _FRICTION_REF),
    Claim("paving_displacement", "On the paving the friction estimate's error falls as the vertical displacement "
          "grows", "sec. 4.2; Table 8", "mean estimation error over the speeds per displacement", "falls",
          paving_error_falls_with_displacement,
          "the paving estimate is dominated by the joint's spike (the sett edges' slopes at full weight: the "
          "thesis's tread modelled as uniformly deflected; docs/friction.md)"),
    Claim("friction_speed", "The friction results do not depend on the speed", "sec. 4.2, 4.3; Tables 6, 8",
          "largest range of an estimation error column over the speeds, points", "little (< 5)",
          friction_speed_effect,
          "our estimate carries the rubber's speed dependence through the master curve and the flash "
          "temperature; " + _FRICTION_REF, threshold=5.0),
    Claim("concrete_vs_experiment", "On the flat concrete the estimate agrees with the experiment within about "
          "2 %", "sec. 4.2; Table 6", "mean |estimation - experimental| error at the largest displacement, points",
          "about 2 (< 5)", concrete_estimate_vs_experiment, _FRICTION_REF, threshold=5.0),
    Claim("concrete_estimate", "On the flat concrete the estimate is within about 6 % (3 mm)", "sec. 4.2; abstract; "
          "Table 6", "mean estimation error at the largest displacement over the speeds, %", "about 6 (< 10)",
          concrete_estimate_error, _FRICTION_REF, threshold=10.0),
    Claim("qc_unstable", "The quarter car becomes unstable above 40 km/h (its 60 km/h results are unreliable), not "
          "below", "sec. 2.1, 2.3, 4.3", "quarter-car runs losing contact or unstable above / at or below 40 km/h",
          "unstable above 40 km/h", quarter_car_stability,
          "see the detail: the runs' contact loss is in results/tables/vehicle_runs.csv (docs/vehicle.md)"),
    Claim("flash_rise", "The flat concrete heats more than the paving (about 20 K against 5 K): the rough "
          "paving's valleys let the tread cool", "sec. 4.2", "mean temperature rise of the tread per surface "
          "(thermal frames after minus before)", "about 20 vs 5 K", flash_rise_by_surface,
          "see the detail: the bench's flash heating follows the contact share and the pressure "
          "(docs/friction.md)"),
    Claim("estimate_displacement", "The friction estimate increases as the vertical displacement increases",
          "sec. 4.3", "the thesis's Klueppel-Zener estimate at the finest scan, mean over the speeds per "
          "displacement", "rises", estimate_rises_with_displacement,
          "here the pressure rises faster with the displacement than the GW penetration, so mu ~ <z_p> / sigma0 "
          "falls (docs/friction.md, 'The estimate falls with displacement')"),
    Claim("concrete_sampling", "The flat block must be sampled at 0.216 mm or finer (coarser scans raise the "
          "estimation error)", "abstract; sec. 4.2, 4.3; Table 7", "the scan step before the largest rise of the "
          "mean error over the speeds (the thesis's limit, read so on its Table 7)", "0.216 mm", concrete_sampling,
          "our error rises at every step from the finest scan on: coarser scans lose slope power of the texture "
          "and the estimate falls away from Table 7's mu = 1 (docs/friction.md, 'Resolution')"),
    Claim("paving_sampling", "The paving must be sampled at 0.144 mm or finer (coarser scans raise the estimation "
          "error)", "abstract; sec. 4.2, 4.3; Table 9", "the scan step before the largest rise of the mean error "
          "over the speeds (the thesis's limit, read so on its Table 9)", "0.144 mm", paving_sampling,
          "the joint's spike shrinks with the scan step, so our paving error falls: our resolution study measures "
          "the joint, not the texture (docs/friction.md, 'Resolution')"),
)


def read_thesis_tables(directory: str | Path) -> tuple[dict[str, pd.DataFrame] | None, str]:
    """The thesis's Tables 2-9 (CSV) by our tables' names, or None and why (the folder is not there).

    Raises
    ------
    ValueError
        Naming the file: a table that cannot be read as CSV.
    """
    d = Path(directory)
    if not d.is_dir():
        return None, f"thesis tables not found at {d}"
    out = {}
    for name, file in THESIS_FILES.items():
        path = d / file
        if path.is_file():
            try:
                out[name] = pd.read_csv(path)
            except (ValueError, pd.errors.ParserError) as err:
                raise ValueError(f"{path}: not a readable CSV table ({err})") from err
    return out, f"read {len(out)} of {len(THESIS_FILES)} thesis tables from {d}"


def thesis_files(directory: str | Path) -> list[str]:
    """The thesis's table files present in ``directory`` (the scorecard rule's optional inputs)."""
    d = Path(directory)
    return [str(d / f) for f in THESIS_FILES.values() if (d / f).is_file()]


def _text(value) -> str:
    if value is None:
        return ""
    if isinstance(value, float):
        return f"{value:.3g}"
    return str(value)


def scorecard(ours: Mapping[str, pd.DataFrame], thesis: Mapping[str, pd.DataFrame] | None,
              claims=CLAIMS) -> pd.DataFrame:
    """One row per claim: the thesis's stated value, the same metric on its tables, ours and the verdict.

    ``agree``: True where ours satisfies the claim, False where not (then
    ``reason`` is this study's explanation), empty where a stage that carries
    it did not run.
    """
    rows = []
    for c in claims:
        value, detail, holds = c.evaluate(ours)
        t_value, t_detail, t_holds = c.evaluate(thesis) if thesis is not None else (None, "", None)
        thesis_text = "" if thesis is None else (
            f"{_text(t_value)} ({t_detail})".strip() + ("" if t_holds is None or t_holds else
                                                         "; the thesis's own table does not satisfy its statement"))
        rows.append({"claim": c.id, "statement": c.statement, "source": c.source, "metric": c.metric_text,
                     "thesis_stated": c.thesis_stated, "thesis_tables": thesis_text, "ours": _text(value),
                     "agree": holds, "detail": detail, "reason": c.reason if holds is False else ""})
    return pd.DataFrame(rows, columns=list(COLUMNS))
