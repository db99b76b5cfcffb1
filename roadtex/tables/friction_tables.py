"""Tables 6-9 of the thesis: Eq. 22 percentage errors of the friction estimate and of the experiment.

What the thesis compared against (its sections 4.2.5, 3.2.6, 3.3.6 and 3.3.7)
---------------------------------------------------------------------------
Every table compares with a *reference curve common to all speeds*, never a run's
estimate with that same run's experiment:

* **Table 6** (flat concrete, 1/2/3 mm displacement x 1-12 m/min, estimation and
  experimental columns). The text: "the percentage error, from equation 22 of the
  estimation and experimental data compared to the experimental trend lines of each
  vertical displacement"; the caption: "compared to a coefficient of one". On the
  concrete the friction "leveled out at one" and its average was "the coefficient of
  friction value of one" (the discussion of Figures 36-38), and the caption is the
  more specific statement, so the reference is the constant ``mu = 1``
  (:data:`TABLE6_REFERENCE`).
* **Table 7** (concrete, 3 mm only, resolutions 0.120-0.240 mm, estimation only):
  "compared to the experimental friction coefficient trend line". Its 0.120 mm column
  equals Table 6's 3 mm estimation column at every speed it lists, so the two share
  one reference: ``mu = 1`` (:data:`TABLE7_REFERENCE`).
* **Table 8** (Belgian paving, 2/3 mm x 1-12 m/min): "between the experimental trend
  line and the estimation data. Since the friction coefficient changed over the paving
  blocks, the data is compared to the experimental trend lines"; caption "compared to
  the average friction coefficient", the trend line being the average over the
  speeds. The reference is the trend line position by position
  (:data:`TABLE8_REFERENCE` = ``"trend"``).
* **Table 9** (paving, 3 mm, resolutions): the text names no reference; its
  0.120 mm column matches Table 8's 3 mm estimation column (10 of 11 speeds
  agree to the printed integer), so it is the trend line too
  (:data:`TABLE9_REFERENCE`).

The reference is a parameter of both table functions: a number (a constant
``mu``) or ``"trend"`` / a trend-line frame.

Eq. 22 and the positions
------------------------
``pct = sqrt(sum (x_ref - x)^2 / sum x_ref^2) * 100``
(:func:`roadtex.tables.percentage_error.percentage_error`), with ``x_ref`` the
reference and ``x`` the estimate or the experiment, summed over positions along
the drag line:

* the position grid is the experiment's (Tables 6 and 8) or the reference
  trend line's / ``positions_m`` (Tables 7 and 9): the 1 mm bins of
  :func:`roadtex.friction.estimate.experimental_trend`;
* estimates (window centres 1 mm apart, each snapped to a scan row) are
  interpolated linearly onto that grid within their span; an estimate at
  most one scan step off a node is the same block position, 30 times
  shorter than the 32 mm footprint each estimate averages over;
* a cell sums over the grid positions where every compared quantity is
  finite: in Tables 6 and 8 the estimate, the experiment and the reference
  together, so both columns of a cell use the same positions.

Inputs are keyed by displacement in mm and speed in m/min (numbers; matched to
within :data:`KEY_RTOL`), the thesis's units in its tables.
"""

from __future__ import annotations

import math
import numbers
from collections.abc import Mapping, Sequence

import numpy as np
import pandas as pd

from roadtex.tables.markdown import write_table
from roadtex.tables.percentage_error import percentage_error

__all__ = [
    "DEFAULT_ESTIMATOR_COLUMN",
    "EXPERIMENT_COLUMN",
    "POSITION_COLUMN",
    "TABLE6_REFERENCE",
    "TABLE7_REFERENCE",
    "TABLE8_REFERENCE",
    "TABLE9_REFERENCE",
    "THESIS_RESOLUTIONS_MM",
    "TREND_COLUMN",
    "VELOCITY_COLUMN",
    "method_note",
    "resolution_column",
    "table6_or_8",
    "table7_or_9",
    "write_friction_table",
]

#: Reference of Table 6 (its caption): a friction coefficient of one.
TABLE6_REFERENCE = 1.0
#: Reference of Table 7: shared with Table 6 (identical 0.120 mm / 3 mm columns).
TABLE7_REFERENCE = TABLE6_REFERENCE
#: Reference of Table 8: the experimental trend line of each displacement.
TABLE8_REFERENCE = "trend"
#: Reference of Table 9: shared with Table 8.
TABLE9_REFERENCE = TABLE8_REFERENCE
#: Scan resolutions of Tables 7 and 9, mm: the 0.120 mm scan and its resamplings.
THESIS_RESOLUTIONS_MM = (0.120, 0.144, 0.168, 0.192, 0.216, 0.240)

#: First column of every table (thesis layout), the sliding speed in m/min.
VELOCITY_COLUMN = "velocity_m_per_min"
POSITION_COLUMN = "x_m"
#: The thesis's estimates are Heinrich/Klueppel's.
DEFAULT_ESTIMATOR_COLUMN = "mu_klueppel"
EXPERIMENT_COLUMN = "mu_experimental"
TREND_COLUMN = "mu_trend"
TREND = "trend"

#: Relative tolerance when matching a displacement or speed key (7 m/min may arrive
#: as 7, 7.0 or 0.11666... * 60).
KEY_RTOL = 1e-9


def _fmt(v: float) -> str:
    return f"{v:g}"


def _disp_columns(d_mm: float) -> tuple[str, str]:
    return f"disp{_fmt(d_mm)}_estimation_pct", f"disp{_fmt(d_mm)}_experimental_pct"


def resolution_column(resolution_mm: float) -> str:
    """Column of Tables 7 and 9 for a resolution, e.g. ``res_0.120mm_pct``."""
    return f"res_{resolution_mm:.3f}mm_pct"


def _velocity_value(v: float):
    return int(v) if float(v).is_integer() else float(v)


def _numbers(values, what: str) -> list[float]:
    if isinstance(values, (str, bytes)) or not isinstance(values, Sequence) or len(values) == 0:
        raise ValueError(f"{what} must be a non-empty sequence of numbers, got {values!r}")
    out = []
    for v in values:
        if not (isinstance(v, numbers.Real) and not isinstance(v, bool) and math.isfinite(v) and v > 0):
            raise ValueError(f"{what} must hold positive numbers, got {v!r}")
        out.append(float(v))
    return out


def _close(a: float, b: float) -> bool:
    return math.isclose(float(a), float(b), rel_tol=KEY_RTOL, abs_tol=0.0)


def _lookup(mapping: Mapping, key: tuple, what: str, describe: str):
    """``mapping[key]`` with the numbers of the key matched to within :data:`KEY_RTOL`."""
    for k, value in mapping.items():
        kk = k if isinstance(k, tuple) else (k,)
        if len(kk) == len(key) and all(_close(a, b) for a, b in zip(kk, key)):
            return value
    have = ", ".join(sorted(str(k) for k in mapping)) or "nothing"
    raise ValueError(f"no {what} for {describe} (have keys: {have})")


def _curve(frame, column: str, what: str) -> tuple[np.ndarray, np.ndarray]:
    """``(x_m, values)`` of a frame, validated."""
    if not isinstance(frame, pd.DataFrame):
        raise TypeError(f"{what} must be a DataFrame with {POSITION_COLUMN!r} and {column!r}, "
                         f"got {type(frame).__name__}")
    missing = [c for c in (POSITION_COLUMN, column) if c not in frame.columns]
    if missing:
        raise ValueError(f"{what} has no column {missing[0]!r} (columns: {list(frame.columns)})")
    x = frame[POSITION_COLUMN].to_numpy(dtype=np.float64)
    y = frame[column].to_numpy(dtype=np.float64)
    if x.size == 0 or not np.all(np.isfinite(x)) or np.any(np.diff(x) <= 0):
        raise ValueError(f"{what}: {POSITION_COLUMN} must be finite and strictly increasing")
    return x, y


def _on_grid(x_src, y_src, grid) -> np.ndarray:
    """Linear interpolation onto ``grid``; NaN outside the source span or next to a NaN node."""
    out = np.full(grid.shape, np.nan)
    if x_src.size == 1:
        out[np.isclose(grid, x_src[0], rtol=0.0, atol=1e-12)] = y_src[0]
        return out
    inside = (grid >= x_src[0]) & (grid <= x_src[-1])
    # np.interp propagates a NaN node into both neighbouring intervals: a failed
    # window never lends its neighbours' values.
    out[inside] = np.interp(grid[inside], x_src, y_src)
    return out


def _same_positions(a, b) -> bool:
    if a.shape != b.shape:
        return False
    scale = max(float(np.max(np.abs(a))), float(np.max(np.abs(b))), 1.0)
    return bool(np.allclose(a, b, rtol=0.0, atol=KEY_RTOL * scale))


def _reference_on(reference, trend_frame, grid, describe: str) -> np.ndarray:
    if trend_frame is None:
        return np.full(grid.shape, float(reference))
    x_t, mu_t = _curve(trend_frame, TREND_COLUMN, f"trend line of {describe}")
    if not _same_positions(x_t, grid):
        raise ValueError(f"positions of {describe} do not match its trend line's: the experiment has "
                         f"{grid.size} positions [{grid[0]:.6g}, {grid[-1]:.6g}] m, the trend line {x_t.size} "
                         f"[{x_t[0]:.6g}, {x_t[-1]:.6g}] m; bin both on one grid (experimental_trend)")
    return mu_t


def _check_reference(reference):
    if isinstance(reference, str):
        if reference != TREND:
            raise ValueError(f"reference must be a number (a constant mu) or {TREND!r}, got {reference!r}")
        return
    if not (isinstance(reference, numbers.Real) and not isinstance(reference, bool) and math.isfinite(reference)
            and reference != 0):
        raise ValueError(f"reference must be a non-zero number (a constant mu) or {TREND!r}, got {reference!r}")


def _pct(ref, test, use) -> float:
    return percentage_error(ref[use], test[use])


def _no_common(describe: str, grid, x_est) -> ValueError:
    return ValueError(f"no common positions for {describe}: the estimate spans [{x_est[0]:.6g}, {x_est[-1]:.6g}] m, "
                      f"the comparison grid [{grid[0]:.6g}, {grid[-1]:.6g}] m, and no position has the estimate, "
                      f"the reference and the experiment all finite")


def _reference_text(reference) -> str:
    if isinstance(reference, str):
        return "the experimental trend line (mean over the speeds of mu at each 1 mm position)"
    return f"a constant mu = {_fmt(float(reference))}"


def table6_or_8(estimates: Mapping, experiments: Mapping, trend: Mapping | None, displacements_mm,
                speeds_m_min, *, reference=TABLE8_REFERENCE,
                estimator_column: str = DEFAULT_ESTIMATOR_COLUMN) -> pd.DataFrame:
    """Eq. 22 error of the estimation and of the experiment against a reference, per displacement and speed.

    The thesis's Tables 6 (concrete, ``reference=TABLE6_REFERENCE``, mu = 1)
    and 8 (paving, ``reference="trend"``); see the module notes for how the
    references were read. Both columns of a cell compare with the same
    reference on the same positions, never the estimate with its own run.

    Parameters
    ----------
    estimates : mapping
        ``(displacement_mm, speed_m_min) -> DataFrame`` of
        :func:`roadtex.friction.estimate.estimate_along_scan` (``x_m`` and
        ``estimator_column``).
    experiments : mapping
        ``(displacement_mm, speed_m_min) -> DataFrame`` with ``x_m`` and
        ``mu_experimental`` (one speed's rows of ``per_speed`` from
        :func:`~roadtex.friction.estimate.experimental_trend`); its ``x_m``
        is the position grid of the cell.
    trend : mapping or None
        ``displacement_mm -> DataFrame`` with ``x_m`` (the experiments' grid)
        and ``mu_trend``; needed only with ``reference="trend"``.
    displacements_mm, speeds_m_min : sequence of float
        Table columns and rows, in order.
    reference : float or "trend", optional
        Constant ``mu`` or the trend line; default ``"trend"`` (Table 8).
    estimator_column : str, optional
        Estimate column compared, default ``mu_klueppel`` (the thesis's model).

    Returns
    -------
    DataFrame
        ``velocity_m_per_min`` then ``disp{d}_estimation_pct`` and
        ``disp{d}_experimental_pct`` per displacement (thesis CSV layout), in %.
        ``attrs``: ``reference``, ``reference_text``, ``n_positions``
        (``"d{d}_v{v}"`` -> positions summed), ``estimator_column``.

    Raises
    ------
    ValueError
        Naming the missing displacement, speed or trend line, the cell whose
        positions do not match its trend line, or the cell without common
        positions.
    """
    _check_reference(reference)
    displacements = _numbers(displacements_mm, "displacements_mm")
    speeds = _numbers(speeds_m_min, "speeds_m_min")
    if reference == TREND and not isinstance(trend, Mapping):
        raise ValueError("reference='trend' needs the trend lines: a mapping displacement_mm -> DataFrame")
    for name, m in (("estimates", estimates), ("experiments", experiments)):
        if not isinstance(m, Mapping):
            raise TypeError(f"{name} must be a mapping (displacement_mm, speed_m_min) -> DataFrame")
    rows = {v: {VELOCITY_COLUMN: _velocity_value(v)} for v in speeds}
    n_positions = {}
    for d in displacements:
        trend_frame = None
        if reference == TREND:
            trend_frame = _lookup(trend, (d,), "trend line", f"displacement {_fmt(d)} mm")
        col_est, col_exp = _disp_columns(d)
        for v in speeds:
            describe = f"displacement {_fmt(d)} mm at {_fmt(v)} m/min"
            est = _lookup(estimates, (d, v), "estimate", describe)
            exp = _lookup(experiments, (d, v), "experiment", describe)
            grid, mu_exp = _curve(exp, EXPERIMENT_COLUMN, f"experiment of {describe}")
            x_est, mu_est_src = _curve(est, estimator_column, f"estimate of {describe}")
            ref = _reference_on(reference, trend_frame, grid, describe)
            mu_est = _on_grid(x_est, mu_est_src, grid)
            use = np.isfinite(mu_est) & np.isfinite(mu_exp) & np.isfinite(ref)
            if not use.any():
                raise _no_common(describe, grid, x_est)
            rows[v][col_est] = _pct(ref, mu_est, use)
            rows[v][col_exp] = _pct(ref, mu_exp, use)
            n_positions[f"d{_fmt(d)}_v{_fmt(v)}"] = int(use.sum())
    columns = [VELOCITY_COLUMN] + [c for d in displacements for c in _disp_columns(d)]
    out = pd.DataFrame([rows[v] for v in speeds], columns=columns)
    out.attrs.update(reference=reference, reference_text=_reference_text(reference), n_positions=n_positions,
                     estimator_column=estimator_column, kind="displacement")
    return out


def table7_or_9(estimates_by_resolution: Mapping, reference, resolutions_mm=THESIS_RESOLUTIONS_MM,
                speeds_m_min=None, *, positions_m=None, experiments: Mapping | None = None,
                estimator_column: str = DEFAULT_ESTIMATOR_COLUMN) -> pd.DataFrame:
    """Eq. 22 error of the estimation against a reference for each scan resolution and speed.

    The thesis's Tables 7 (concrete, 3 mm, ``reference=TABLE7_REFERENCE``,
    mu = 1) and 9 (paving, 3 mm, the 3 mm trend line): one displacement, the
    0.120 mm scan and its resamplings (:func:`roadtex.friction.scan.resample`).

    Parameters
    ----------
    estimates_by_resolution : mapping
        ``(resolution_mm, speed_m_min) -> DataFrame`` of
        :func:`~roadtex.friction.estimate.estimate_along_scan`.
    reference : float or DataFrame
        A constant ``mu`` (then ``positions_m`` gives the grid) or the trend
        line of the displacement (``x_m``, ``mu_trend``; its ``x_m`` is the
        grid).
    resolutions_mm : sequence of float, optional
        Columns, default :data:`THESIS_RESOLUTIONS_MM`.
    speeds_m_min : sequence of float
        Rows (Table 7 has no 1 m/min row, Table 9 no 3 m/min row).
    positions_m : array_like, optional
        Position grid for a constant reference (the experiments' grid, so the
        0.120 mm column reproduces the estimation column of Table 6/8).
    experiments : mapping, optional
        ``speed_m_min -> DataFrame`` (``x_m``, ``mu_experimental``) of the
        displacement: positions where that speed's experiment is undefined are
        left out, as in :func:`table6_or_8`, so the native column reproduces
        the estimation column of Table 6/8 position for position (the thesis's
        tables agree there).
    estimator_column : str, optional

    Returns
    -------
    DataFrame
        ``velocity_m_per_min`` then ``res_{r:.3f}mm_pct`` per resolution, in %.
        ``attrs`` as in :func:`table6_or_8`.

    Raises
    ------
    ValueError
        Naming the missing resolution/speed, or the cell without common positions.
    """
    resolutions = _numbers(resolutions_mm, "resolutions_mm")
    if speeds_m_min is None:
        raise ValueError("speeds_m_min is required (the thesis's Tables 7 and 9 list different speeds)")
    speeds = _numbers(speeds_m_min, "speeds_m_min")
    if not isinstance(estimates_by_resolution, Mapping):
        raise TypeError("estimates_by_resolution must be a mapping (resolution_mm, speed_m_min) -> DataFrame")
    if isinstance(reference, pd.DataFrame):
        grid, ref = _curve(reference, TREND_COLUMN, "reference trend line")
        if positions_m is not None and not _same_positions(np.asarray(positions_m, dtype=np.float64), grid):
            raise ValueError("positions_m do not match the reference trend line's positions")
        ref_key = TREND
    else:
        _check_reference(reference)
        if reference == TREND:
            raise ValueError("pass the trend line itself (a DataFrame with x_m and mu_trend) as the reference")
        if positions_m is None:
            raise ValueError("a constant reference needs positions_m, the grid the estimates are compared on")
        grid = np.asarray(positions_m, dtype=np.float64)
        if grid.ndim != 1 or grid.size == 0 or not np.all(np.isfinite(grid)) or np.any(np.diff(grid) <= 0):
            raise ValueError("positions_m must be a non-empty, finite, strictly increasing 1-D array")
        ref = np.full(grid.shape, float(reference))
        ref_key = reference
    rows = []
    n_positions = {}
    for v in speeds:
        row = {VELOCITY_COLUMN: _velocity_value(v)}
        defined = np.ones(grid.shape, dtype=bool)
        if experiments is not None:
            exp = _lookup(experiments, (v,), "experiment", f"{_fmt(v)} m/min")
            x_exp, mu_exp = _curve(exp, EXPERIMENT_COLUMN, f"experiment at {_fmt(v)} m/min")
            defined = np.isfinite(_on_grid(x_exp, mu_exp, grid))
        for r in resolutions:
            describe = f"resolution {r:.3f} mm at {_fmt(v)} m/min"
            est = _lookup(estimates_by_resolution, (r, v), "estimate", describe)
            x_est, mu_src = _curve(est, estimator_column, f"estimate of {describe}")
            mu = _on_grid(x_est, mu_src, grid)
            use = np.isfinite(mu) & np.isfinite(ref) & defined
            if not use.any():
                raise _no_common(describe, grid, x_est)
            row[resolution_column(r)] = _pct(ref, mu, use)
            n_positions[f"r{r:.3f}_v{_fmt(v)}"] = int(use.sum())
        rows.append(row)
    out = pd.DataFrame(rows, columns=[VELOCITY_COLUMN] + [resolution_column(r) for r in resolutions])
    out.attrs.update(reference=ref_key, reference_text=_reference_text(ref_key), n_positions=n_positions,
                     estimator_column=estimator_column, kind="resolution",
                     experiment_positions=experiments is not None)
    return out


def method_note(df: pd.DataFrame) -> str:
    """The method paragraph of a friction table (from its ``attrs``)."""
    attrs = df.attrs
    if "reference_text" not in attrs:
        raise ValueError("the table carries no method attrs: build it with table6_or_8 or table7_or_9")
    counts = list(attrs.get("n_positions", {}).values())
    span = f"{min(counts)}-{max(counts)}" if counts else "no"
    where = ("the estimate, the reference and that speed's experiment are all"
             if attrs.get("kind") == "displacement" or attrs.get("experiment_positions") else
             "the estimate and the reference are both")
    compared = ("the estimation (" + attrs["estimator_column"] + ") and the experiment"
                if attrs.get("kind") == "displacement" else "the estimation (" + attrs["estimator_column"] + ")")
    return (
        "Percentage error by the thesis's Eq. 22, sqrt(sum (mu_ref - mu)^2 / sum mu_ref^2) x 100, of "
        f"{compared} against {attrs['reference_text']}, as in the thesis: every run is compared with a "
        "reference common to all speeds, not with its own experiment. Sums run over the 1 mm positions "
        f"along the drag line (block centre, CNC frame) where {where} finite; estimates "
        "(window centres) are interpolated linearly onto those positions. "
        f"Positions per cell: {span}."
    )


def write_friction_table(df: pd.DataFrame, csv_path, md_path, title: str, notes: str = "") -> None:
    """Write a friction table as CSV and Markdown with its method note (Eq. 22, reference, positions)."""
    text = method_note(df) + (f"\n\n{notes}" if notes else "")
    write_table(df, csv_path, md_path, title, text)
