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
from collections.abc import Callable, Mapping
from pathlib import Path

import numpy as np
import pandas as pd

__all__ = ["CLAIMS", "CLAIMS_NOTE", "CLAIMS_TITLE", "COLUMNS", "Claim", "read_thesis_tables", "scorecard"]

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
    """A table or column the metric needs is not there (a stage that did not run)."""


def _table(tables: Mapping, name: str) -> pd.DataFrame:
    if tables is None or name not in tables:
        raise _Missing(f"no {name}")
    return tables[name]


def _whole(df: pd.DataFrame, channels) -> pd.DataFrame:
    """Rows of the whole window (our tables) or all rows (the thesis's), for ``channels``, indexed by channel."""
    if "window" in df.columns:
        df = df[df["window"] == "whole"]
    df = df[df["channel"].isin(channels)]
    if df.empty:
        raise _Missing("no rows of those channels")
    return df


def _columns(df: pd.DataFrame, prefix: str, suffix: str = "_pct") -> list[str]:
    cols = [c for c in df.columns if c.startswith(prefix) and c.endswith(suffix)
            and not any(k in c for k in ("spread", "offset", "heldout", "extended"))]
    if not cols:
        raise _Missing(f"no {prefix}*{suffix} columns")
    return cols


def _mm(col: str) -> float:
    return float(col.split("_")[1].removesuffix("mm"))


# --- metrics: (tables) -> (value, detail) -------------------------------------------------------


def speed_change_of_force_errors(tables):
    df = _whole(_table(tables, "quarter_car_speed"), FORCES)
    cols = _columns(df, "speed_")
    if len(cols) < 2:
        raise _Missing("fewer than two speeds")
    spread = df.set_index("channel")[cols].max(axis=1) - df.set_index("channel")[cols].min(axis=1)
    worst = spread.idxmax()
    return float(spread.max()), f"largest change {worst} over {', '.join(c.split('_')[1] for c in cols)}"


def tyre_resolution_force_errors(tables):
    df = _whole(_table(tables, "table2_tyre_resolution"), FORCES)
    cols = _columns(df, "road_")
    k = np.unravel_index(np.nanargmax(df[cols].to_numpy(dtype=float)), (len(df), len(cols)))
    row = df.iloc[k[0]]
    return float(row[cols[k[1]]]), f"{row['channel']}, {row['tyre_resolution']} tyre, {cols[k[1]]}"


def fz_growth(tables):
    df = _whole(_table(tables, "table3_quarter_car_road_resolution"), FORCES).set_index("channel")
    cols = sorted(_columns(df, "road_"), key=_mm)
    if len(cols) < 2 or "Fz" not in df.index:
        raise _Missing("fewer than two road steps or no Fz")
    fz = df.loc["Fz", cols].to_numpy(dtype=float)
    largest = df[cols[-1]].astype(float).idxmax()
    grows = bool(np.all(np.diff(fz) > 0))
    return (f"{fz[0]:.3g} -> {fz[-1]:.3g}",
            f"Fz {' / '.join(f'{v:.3g}' for v in fz)} % at {' / '.join(f'{_mm(c):g}' for c in cols)} mm; "
            f"{'grows' if grows else 'does not grow'}; largest force error at {_mm(cols[-1]):g} mm: {largest}",
            grows and largest == "Fz")


def qc_errors_at_10mm(tables):
    df = _whole(_table(tables, "table3_quarter_car_road_resolution"), CHANNELS).set_index("channel")
    col = "road_10mm_pct"
    if col not in df.columns:
        raise _Missing("no 10 mm road")
    return float(df[col].max()), f"largest: {df[col].astype(float).idxmax()}"


def trailer_change_with_resolution(tables):
    df = _whole(_table(tables, "table4_trailer_sim_vs_experiment"), CHANNELS).set_index("channel")
    cols = _columns(df, "road_")
    if len(cols) < 2:
        raise _Missing("fewer than two road resolutions")
    spread = df[cols].max(axis=1) - df[cols].min(axis=1)
    return float(spread.max()), f"largest change {spread.idxmax()} over {', '.join(f'{_mm(c):g}' for c in cols)} mm"


def trailer_vs_1mm(tables):
    df = _whole(_table(tables, "table5_trailer_sim_vs_1mm_sim"), CHANNELS).set_index("channel")
    col = max(_columns(df, "road_"), key=_mm)
    return float(df[col].max()), f"largest: {df[col].astype(float).idxmax()} at {_mm(col):g} mm"


def _falls_with_displacement(df):
    cols = sorted((c for c in df.columns if c.startswith("disp") and c.endswith("_estimation_pct")),
                  key=lambda c: float(c[4:].split("_")[0]))
    if not cols:
        raise _Missing("no estimation columns")
    if len(cols) < 2:
        raise _Missing("fewer than two displacements")
    means = [float(df[c].mean()) for c in cols]
    return means, [c[4:].split("_")[0] for c in cols]


def estimate_error_falls_with_displacement(tables):
    parts, ok = [], True
    for name, surface in (("table6_concrete_displacement", "concrete"), ("table8_paving_displacement", "paving")):
        means, ds = _falls_with_displacement(_table(tables, name))
        ok &= bool(np.all(np.diff(means) < 0))
        parts.append(f"{surface} {' / '.join(f'{m:.3g}' for m in means)} % at {' / '.join(ds)} mm")
    return ("falls" if ok else "does not fall"), "; ".join(parts) + " (means over the speeds)", ok


def _sampling(tables, name, limit_mm):
    df = _table(tables, name)
    cols = sorted(_columns(df, "res_"), key=lambda c: float(c.split("_")[1].removesuffix("mm")))
    means = {float(c.split("_")[1].removesuffix("mm")): float(df[c].mean()) for c in cols}
    under = [r for r, m in means.items() if m < 10.0]
    at = next((m for r, m in means.items() if math.isclose(r, limit_mm, rel_tol=1e-6)), None)
    if at is None:
        raise _Missing(f"no {limit_mm:g} mm scan")
    coarsest = max(under) if under else None
    detail = (f"mean error {at:.3g} % at {limit_mm:g} mm; coarsest scan under 10 %: "
              f"{'none' if coarsest is None else f'{coarsest:g} mm'}")
    return at, detail, bool(at < 10.0)


def concrete_sampling(tables):
    return _sampling(tables, "table7_concrete_resolution", 0.216)


def paving_sampling(tables):
    return _sampling(tables, "table9_paving_resolution", 0.144)


def concrete_estimate_error(tables):
    df = _table(tables, "table6_concrete_displacement")
    col = max((c for c in df.columns if c.startswith("disp") and c.endswith("_estimation_pct")),
              key=lambda c: float(c[4:].split("_")[0]), default=None)
    if col is None:
        raise _Missing("no estimation columns")
    return float(df[col].mean()), f"{col} mean over the speeds"


@dataclasses.dataclass(frozen=True)
class Claim:
    """One conclusion of the thesis and how it is read on the tables.

    ``metric(tables)`` returns ``(value, detail)`` and the claim holds when
    ``holds(value)``, or ``(value, detail, holds)`` for claims that are no
    single threshold. ``reason`` is this study's explanation when ours does
    not hold (with the docs section that measures it).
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
        """``(value, detail, holds)``; value None with the reason when the tables are missing."""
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


CLAIMS = (
    Claim("qc_speed", "Speed has little to no effect: the quarter car's tyre forces on the 15 mm road against "
          "the 1 mm road change by under 5 % with speed", "sec. 4.1, 2.3; abstract",
          "largest change of Fx, Fy, Fz's Eq. 22 error (15 vs 1 mm) across the speeds, points", "< 5",
          speed_change_of_force_errors,
          "Fx changes most: at walking pace the brush tyre's longitudinal force is small and its shape over the "
          "setts changes with the contact's slip; Fy, Fz change by a few points (docs/vehicle.md, speed study)",
          threshold=5.0),
    Claim("tyre_resolution", "Halving or doubling the tyre resolution changes the forces by under 5 % (Table 2: "
          "at most 4 %)", "sec. 4.1; Table 2", "largest Eq. 22 error of Fx, Fy, Fz against the standard tyre, %",
          "< 5", tyre_resolution_force_errors,
          "our Fy comes only from the setts' lateral slopes under the element footprint, whose width is the strip "
          "pitch (20 / 10 / 5 mm): the tyre resolution changes the averaging of a near-zero-mean signal, which "
          "Eq. 22 scores high (docs/vehicle.md)", threshold=5.0),
    Claim("fz_growth", "The quarter car's normal force error grows most with the road step: 5 % at 5 mm to 22 % at "
          "15 mm, the largest of the forces", "sec. 4.1; Table 3", "Fz's Eq. 22 error at 5 and 15 mm against "
          "1 mm; grows and is the largest force error", "5 -> 22, largest", fz_growth,
          "Eq. 22 keeps the mean, and Fz carries the 3.6 kN static load in its denominator: our Fz fluctuation "
          "changes by tens of newtons and scores about 1 %; the thesis's 22 % would need fluctuations as large "
          "as the static load (docs/vehicle.md, 'What differs')"),
    Claim("qc_10mm", "A 10 mm road keeps the quarter car's errors under 10 %", "sec. 4.1, 4.3; abstract",
          "largest Eq. 22 error of any channel on the 10 mm road against 1 mm, %", "< 10", qc_errors_at_10mm,
          "our Fy and My have near-zero means (the car has no lateral freedom; My is rolling resistance and the "
          "brush's moment), so Eq. 22 measures their shape, not their size (docs/vehicle.md)", threshold=10.0),
    Claim("trailer_resolution", "The trailer against the measurement changes by under about 2-5 % with the road "
          "resolution", "sec. 4.1; abstract; Table 4", "largest change of a channel's Eq. 22 error over the road "
          "resolutions, points", "< 5 (2 in Table 4)", trailer_change_with_resolution,
          "Fx, Fz, Mx, Mz change by under 2 points; Fy at 15 mm and My (a near-zero channel) change more "
          "(docs/vehicle.md, Table 4)", threshold=5.0),
    Claim("trailer_vs_1mm", "Against the 1 mm simulation the trailer's errors stay under 10 % (Table 5: Mz 12 %)",
          "abstract; sec. 4.1; Table 5", "largest Eq. 22 error of any channel at the coarsest road, %", "< 10",
          trailer_vs_1mm,
          "My, rolling resistance about zero, scores its shape; Fy grows at 15 mm where the setts' lateral slopes "
          "are averaged away (docs/vehicle.md)", threshold=10.0),
    Claim("friction_displacement", "The friction estimate's error falls as the vertical displacement grows, on "
          "both surfaces", "sec. 4.2; Tables 6, 8", "mean estimation error over the speeds per displacement",
          "falls", estimate_error_falls_with_displacement,
          "our Klueppel estimate falls with displacement (the pressure rises faster than the GW penetration) while "
          "Table 6's reference is mu = 1 and the bench is hysteresis only (0.22-0.27), so the 2 mm error is low by "
          "accident; on the paving the joint's spike dominates (docs/friction.md)"),
    Claim("concrete_sampling", "The flat block must be sampled at 0.216 mm or finer for estimation errors under "
          "10 %", "abstract; sec. 4.2, 4.3; Table 7", "mean estimation error at 0.216 mm over the speeds, %",
          "< 10 at 0.216 mm", concrete_sampling,
          "against Table 7's mu = 1 our estimate scores 30-41 % already at 0.120 mm (the bench has no adhesion); "
          "the error does grow with the step, the thesis's direction (docs/friction.md)"),
    Claim("paving_sampling", "The paving must be sampled at 0.144 mm or finer for estimation errors under 10 %",
          "abstract; sec. 4.2, 4.3; Table 9", "mean estimation error at 0.144 mm over the speeds, %",
          "< 10 at 0.144 mm", paving_sampling,
          "the Klueppel integral takes the sett edges' slopes at full weight over the joint (the thesis's tread "
          "modelled as uniformly deflected): the spike dominates and falls with the step (docs/friction.md)"),
    Claim("concrete_estimate", "On the flat concrete the estimate is within about 6 % (3 mm)", "sec. 4.2; abstract; "
          "Table 6", "mean estimation error at the largest displacement over the speeds, %", "about 6 (< 10)",
          concrete_estimate_error,
          "the thesis's Klueppel estimate with one Zener per speed overestimates the bench by about 3 at 3 mm; the "
          "rubber from the 5-70 rad/s loop is the stage's largest uncertainty (docs/friction.md)", threshold=10.0),
)


def read_thesis_tables(directory: str | Path) -> tuple[dict[str, pd.DataFrame] | None, str]:
    """The thesis's Tables 2-9 (CSV) by our tables' names, or None and why (the folder is not there)."""
    d = Path(directory)
    if not d.is_dir():
        return None, f"thesis tables not found at {d}"
    out = {}
    for name, file in THESIS_FILES.items():
        path = d / file
        if path.is_file():
            out[name] = pd.read_csv(path)
    return out, f"read {len(out)} of {len(THESIS_FILES)} thesis tables from {d}"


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
            f"{_text(t_value)} ({t_detail})" + ("" if t_holds is None or t_holds else "; the thesis's own table "
                                                "does not satisfy its statement"))
        rows.append({"claim": c.id, "statement": c.statement, "source": c.source, "metric": c.metric_text,
                     "thesis_stated": c.thesis_stated, "thesis_tables": thesis_text, "ours": _text(value),
                     "agree": holds, "detail": detail, "reason": c.reason if holds is False else ""})
    return pd.DataFrame(rows, columns=list(COLUMNS))
