"""Diagnosis cases from the vehicle stage's run series: a measured log against its simulation.

The measured log is aligned to the simulation on distance by the Fz
cross-correlation the vehicle tables use
(:func:`roadtex.tables.percentage_error.align_offset_m`: the light gate's start
error), both are resampled on one distance grid over their overlap (less the
settling distance at the start), each sample gets the surface of its segment
as label, and the time per grid step comes from the run's speed, so that
candidates acting in time (a transducer lag) and in distance (enveloping,
relaxation length) can be told apart across speeds. Sensitivities for the
baseline re-fit are the differences between re-simulations with one model
parameter perturbed and the simulation, on the same grid.
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np
import pandas as pd

from roadtex.diagnosis.engine import Case
from roadtex.tables.percentage_error import (
    DISTANCE,
    align_offset_m,
    distance_grid,
    resample_on_distance,
)

__all__ = ["segment_labels", "vehicle_case"]

ANGLE = "angle_rad"


def segment_labels(distance_m, segments) -> np.ndarray:
    """The ``surface`` of the segment each distance lies in (``""`` outside every segment)."""
    x = np.asarray(distance_m, dtype=np.float64)
    out = np.full(x.shape, "", dtype=object)
    for s in segments:
        inside = (x >= float(s["x_start_m"])) & (x < float(s["x_end_m"]))
        out[inside] = str(s["surface"])
    return out


def _channel(series: pd.DataFrame, wheel: str, channel: str) -> pd.DataFrame:
    col = f"{wheel}_{channel}"
    if col not in series.columns or DISTANCE not in series.columns:
        raise ValueError(f"the series has no {DISTANCE!r} or {col!r} column")
    return series[[DISTANCE, col]].rename(columns={col: channel})


def _angle_offset(measured, wm, simulated, ws, offset_m, grid) -> float | None:
    """The measured wheel's angle less the simulated one's at the same distance (circular mean), rad;
    None when either series has no wheel angle (a log without an encoder).

    A tyre that is not round (a run-out) acts at the wheel's angle, which each
    repeat starts at its own value: the candidate rotates its sensitivities by it.
    """
    col_m, col_s = f"{wm}_{ANGLE}", f"{ws}_{ANGLE}"
    if col_m not in measured.columns or col_s not in simulated.columns:
        return None
    m = measured[[DISTANCE, col_m]].rename(columns={col_m: ANGLE})
    m[DISTANCE] = m[DISTANCE] + offset_m
    s = simulated[[DISTANCE, col_s]].rename(columns={col_s: ANGLE})
    d = (resample_on_distance(m, [ANGLE], grid)[ANGLE].to_numpy()
         - resample_on_distance(s, [ANGLE], grid)[ANGLE].to_numpy())
    d = d[np.isfinite(d)]
    return float(np.angle(np.mean(np.exp(1j * d)))) if d.size else None


def vehicle_case(case_id: str, measured: pd.DataFrame, measured_meta: Mapping, simulated: pd.DataFrame,
                 simulated_meta: Mapping, channel: str, *, training: bool, step_m: float = 1e-3,
                 max_shift_m: float = 0.1, exclude_start_m: float = 0.25,
                 sensitivities: Mapping | None = None, cross_channels=()) -> Case:
    """One channel of a measured run against its simulation as a :class:`~roadtex.diagnosis.engine.Case`.

    Parameters
    ----------
    case_id : str
    measured, simulated : DataFrame
        Run series (docs/formats.md) with ``distance_m`` and
        ``<wheel>_<channel>`` of their ``measured_wheel``.
    measured_meta, simulated_meta : mapping
        Their ``run.json``: ``measured_wheel``, ``speed_kmh``, ``segments``
        (the simulation's are used).
    channel : str
        ``fx_N`` ... ``mz_N_m``.
    training : bool
    step_m, max_shift_m, exclude_start_m : float
        Grid step, alignment search range and settling distance, m.
    sensitivities : mapping, optional
        ``parameter -> simulated series`` of re-simulations with that
        parameter perturbed (same run otherwise).
    cross_channels : sequence of str
        Other channels whose simulated signals the case carries (for a
        cross-talk candidate: the transducer leaking one channel into another).

    Returns
    -------
    Case
        ``meta`` holds ``offset_m`` (added to the measured distance),
        ``speed_kmh``, ``distance_m`` (the grid), ``sensitivities`` and
        ``cross`` (``channel -> simulated signal`` on the grid) and
        ``angle_offset_rad`` (the measured wheel angle less the simulated one,
        or None without angles).
    """
    wm, ws = measured_meta["measured_wheel"], simulated_meta["measured_wheel"]
    sim_fz, meas_fz = _channel(simulated, ws, "fz_N"), _channel(measured, wm, "fz_N")
    offset = align_offset_m(sim_fz, meas_fz, "fz_N", max_shift_m, step_m)
    meas = _channel(measured, wm, channel)
    meas[DISTANCE] = meas[DISTANCE] + offset
    sim = _channel(simulated, ws, channel)
    lo = max(meas[DISTANCE].iloc[0], sim[DISTANCE].iloc[0]) + exclude_start_m
    hi = min(meas[DISTANCE].iloc[-1], sim[DISTANCE].iloc[-1])
    sens_series = {}
    for name, s in (sensitivities or {}).items():
        sens_series[name] = _channel(s, ws, channel)
        hi = min(hi, sens_series[name][DISTANCE].iloc[-1])
        lo = max(lo, sens_series[name][DISTANCE].iloc[0] + exclude_start_m)
    if not hi > lo + 10 * step_m:
        raise ValueError(f"case {case_id}: the runs overlap on too short a distance ({lo:.3f}..{hi:.3f} m)")
    grid = distance_grid(lo, hi, step_m)
    m = resample_on_distance(meas, [channel], grid)[channel].to_numpy()
    p = resample_on_distance(sim, [channel], grid)[channel].to_numpy()
    sens = {name: resample_on_distance(s, [channel], grid)[channel].to_numpy() - p
            for name, s in sens_series.items()}
    cross = {}
    for other in cross_channels:
        if other != channel:
            cross[other] = resample_on_distance(_channel(simulated, ws, other), [other], grid)[other].to_numpy()
    angle_offset = _angle_offset(measured, wm, simulated, ws, offset, grid)
    speed_m_s = float(measured_meta["speed_kmh"]) / 3.6
    return Case(case_id, training, step_m, m, p, time_step_s=step_m / speed_m_s,
                labels=segment_labels(grid, simulated_meta.get("segments", [])),
                meta={"offset_m": float(offset), "speed_kmh": float(measured_meta["speed_kmh"]),
                      "distance_m": grid, "sensitivities": sens, "channel": channel,
                      "cross": cross, "angle_offset_rad": angle_offset})
