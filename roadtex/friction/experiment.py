"""The force-table experiments of one surface: per-run summary, mu on positions and trend lines.

Processing of the drag logs (:mod:`roadtex.friction.force_table`) for a whole
surface: every run's steady sliding, normal load and static peak
(:func:`run_summary`), ``mu = Fx / Fz`` in 1 mm bins of CNC position for each
displacement and speed, and the thesis's trend line (the mean over speeds at
each position) per displacement (:func:`surface_experiment`). The position
grid is the drag line of the runs (manifest ``drag_line``) at
``position_step_m``: the same frame as the scan, so estimates and
experiments meet position by position.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
import pandas as pd

from roadtex.errors import InputError
from roadtex.friction import force_table
from roadtex.friction.estimate import experimental_trend

__all__ = ["RUN_COLUMNS", "DragLog", "position_grid", "run_summary", "surface_experiment"]

#: Columns of :func:`run_summary`.
RUN_COLUMNS = ("run", "surface", "displacement_mm", "speed_m_min", "repeat", "cruise_speed_m_s", "fz_mean_N",
               "fz_std_N", "mu_steady", "mu_peak", "x_sliding_start_m", "x_sliding_stop_m", "cop_offset_mm",
               "cop_offset_std_mm", "n_samples")


class DragLog:
    """One drag run: its log (:func:`~roadtex.friction.force_table.read_force_log`) and manifest fields.

    ``table_origin`` (:class:`~roadtex.friction.force_table.TableOrigin`, optional) is where the table's
    moments are taken about: with it the run summary gives the centre of pressure.
    """

    def __init__(self, run_id: str, df: pd.DataFrame, surface: str, displacement_mm: float, speed_m_min: float,
                 repeat: int, table_origin: force_table.TableOrigin | None = None):
        self.run_id, self.df, self.surface = run_id, df, surface
        self.displacement_mm, self.speed_m_min, self.repeat = float(displacement_mm), float(speed_m_min), int(repeat)
        self.table_origin = table_origin

    @property
    def speed_m_s(self) -> float:
        return self.speed_m_min / 60.0


def position_grid(x_start_m: float, x_end_m: float, step_m: float) -> np.ndarray:
    """Bin centres from ``x_start_m`` to ``x_end_m`` (inclusive within rounding) every ``step_m``."""
    if not (math.isfinite(x_start_m) and math.isfinite(x_end_m) and x_end_m > x_start_m and step_m > 0):
        raise ValueError(f"a drag line needs x_end_m > x_start_m and a positive step, got {x_start_m!r}, "
                         f"{x_end_m!r}, {step_m!r}")
    n = int(math.floor((x_end_m - x_start_m) / step_m + 1e-9)) + 1
    return x_start_m + step_m * np.arange(n)


def run_summary(runs: Sequence[DragLog], min_fz_N: float = force_table.DEFAULT_MIN_FZ_N) -> pd.DataFrame:
    """One row per run: steady sliding's load and ``mu`` and the static peak (:data:`RUN_COLUMNS`)."""
    rows = []
    for r in runs:
        try:
            w = force_table.sliding_window(r.df, min_fz_N=min_fz_N)
        except ValueError as err:
            path = r.df.attrs.get("path")
            if path:
                raise InputError(path, "fx_N/fz_N", f"no steady sliding found: {err}") from err
            raise ValueError(f"run {r.run_id}: no steady sliding found: {err}") from err
        fz = r.df["fz_N"].to_numpy()[w.mask_slice]
        x = r.df["x_m"].to_numpy()
        cop, cop_sd = float("nan"), float("nan")
        if r.table_origin is not None:
            # Offset of the centre of pressure from the block centre as the CNC reads it, in steady
            # sliding: it includes the block's shear under the friction force (the face lags the
            # holder, 0.3-1 mm on the virtual bench) beside a tilt's millimetres.
            x_cp, _ = force_table.centre_of_pressure(r.df, r.table_origin, min_fz_N=min_fz_N)
            u = (x_cp - x)[w.mask_slice]
            u = u[np.isfinite(u)]
            if u.size:
                cop, cop_sd = float(np.mean(u)) * 1e3, float(np.std(u)) * 1e3
        rows.append({"run": r.run_id, "surface": r.surface, "displacement_mm": r.displacement_mm,
                     "speed_m_min": r.speed_m_min, "repeat": r.repeat, "cruise_speed_m_s": w.speed_m_s,
                     "fz_mean_N": float(np.mean(fz)), "fz_std_N": float(np.std(fz)), "mu_steady": w.steady_mu,
                     "mu_peak": w.peak_mu, "x_sliding_start_m": float(x[w.start]),
                     "x_sliding_stop_m": float(x[w.stop - 1]), "cop_offset_mm": cop, "cop_offset_std_mm": cop_sd,
                     "n_samples": len(r.df)})
    return pd.DataFrame(rows, columns=list(RUN_COLUMNS)).sort_values(
        ["displacement_mm", "speed_m_min", "repeat"], ignore_index=True)


def surface_experiment(runs: Sequence[DragLog], x_grid_m, min_fz_N: float = force_table.DEFAULT_MIN_FZ_N
                       ) -> tuple[pd.DataFrame, pd.DataFrame]:
    """``mu`` on positions per displacement and speed, and the trend line per displacement.

    Returns
    -------
    positions : DataFrame
        ``displacement_mm``, ``speed_m_min``, ``x_m``, ``mu_experimental``,
        ``n_runs`` (repeats averaged).
    trend : DataFrame
        ``displacement_mm``, ``x_m``, ``mu_trend``, ``n_speeds``.
    """
    if not runs:
        raise ValueError("no drag runs for this surface")
    per_d: dict[float, list[DragLog]] = {}
    for r in runs:
        per_d.setdefault(r.displacement_mm, []).append(r)
    positions, trends = [], []
    for d in sorted(per_d):
        per_speed, trend = experimental_trend([(r.df, r.speed_m_s) for r in per_d[d]], x_grid_m, min_fz_N)
        per_speed.insert(0, "displacement_mm", d)
        per_speed.insert(1, "speed_m_min", per_speed.pop("speed_m_s") * 60.0)
        positions.append(per_speed)
        trend.insert(0, "displacement_mm", d)
        trends.append(trend)
    return pd.concat(positions, ignore_index=True), pd.concat(trends, ignore_index=True)
