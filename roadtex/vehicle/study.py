"""A vehicle run from the study's configuration (``config.vehicle``).

:func:`run_from_config` is what one ``simulate_vehicle`` job does: it builds the
quarter car or the trailer, the tyre at the requested resolution and the
road(s) from a road grid and its section's segments, runs it and returns the
run series with its metadata (docs/formats.md).
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from roadtex.surface.grid import RoadGrid
from roadtex.vehicle.extension import ModelExtension
from roadtex.vehicle.road_surface import DEFAULT_MU
from roadtex.vehicle.runs import (
    SimulationSettings,
    flat_track,
    flat_track_height,
    level_on_segments,
    road_surface,
    simulate_quarter_car,
    simulate_trailer,
)
from roadtex.vehicle.trailer import TrailerParams
from roadtex.vehicle.tyre import TyreParams

VEHICLES = ("quarter_car", "trailer")


def _track_y(grid: RoadGrid, configured) -> float:
    lo, hi = float(grid.y[0]), float(grid.y[-1])
    y = 0.5 * (lo + hi) if configured is None else float(configured)
    if not lo <= y <= hi:
        raise ValueError(f"track_y_m={y} lies outside the road grid's y range [{lo:.4g}, {hi:.4g}] m")
    return y


def section_length_m(segments: list[dict]) -> float:
    if not segments:
        raise ValueError("the section has no segments to take its length from")
    return max(float(s["x_end_m"]) for s in segments)


def run_from_config(vehicle: str, grid: RoadGrid, segments: list[dict], cfg: dict, speed_kmh: float,
                    tyre_resolution: str, progress=None,
                    extension: ModelExtension | None = None, locked_wheels: bool = False) -> tuple[pd.DataFrame, dict]:
    """One run of the study.

    Parameters
    ----------
    vehicle : {"quarter_car", "trailer"}
    grid : RoadGrid
        The road under the (left) wheel, section coordinates.
    segments : list of dict
        The section's segments from the campaign manifest (``name``,
        ``x_start_m``, ``x_end_m``, ``surface``).
    cfg : dict
        ``config["vehicle"]``.
    speed_kmh : float
    tyre_resolution : {"half", "standard", "double"}
    extension : ModelExtension, optional
        A change of the model (a sensitivity run or the diagnosis's extended
        model; :mod:`roadtex.vehicle.extension`), recorded in the metadata.
    locked_wheels : bool
        The trailer towed with both wheels locked (a skid run); the quarter car
        has no such run.

    Returns
    -------
    series, meta
    """
    if vehicle not in VEHICLES:
        raise ValueError(f"vehicle must be one of {VEHICLES}, got {vehicle!r}")
    settings = SimulationSettings.from_config(cfg["simulation"])
    ext = extension or ModelExtension()
    tyre = ext.tyre(TyreParams.from_config({**cfg.get("tyre", {}), "resolution": tyre_resolution}))
    trailer = ext.trailer(TrailerParams.from_config(cfg["trailer"]))
    length = section_length_m(segments)
    if vehicle == "quarter_car":
        rc = cfg["quarter_car_run"]
        y = _track_y(grid, rc["track_y_m"])
        if ext.surface_mu:
            raise ValueError("a quarter-car run has one friction coefficient: surface_mu does not apply")
        if locked_wheels:
            raise ValueError("locked_wheels applies to the trailer (a towed skid run), not to the quarter car")
        if ext.axle_mode or ext.wheel_runout:
            raise ValueError("axle_mode and wheel_runout apply to the trailer (its axle, its measured wheel), "
                             "not to the quarter car")
        series, meta = simulate_quarter_car(ext.grid(grid, segments, y), trailer.quarter_car(), tyre, speed_kmh, settings,
                                            float(rc["start_x_m"]), length - float(rc["end_margin_m"]), y,
                                            progress=progress)
        meta["quarter_car_from"] = "trailer: one wheel, the body mass on its spring at rest"
    else:
        rc = cfg["trailer_run"]
        y = _track_y(grid, rc["track_y_m"])
        if rc["level"]:
            grid, fit = level_on_segments(grid, segments, rc["flat_reference_surfaces"])
        z_flat = flat_track_height(grid, segments, rc["flat_reference_surfaces"])
        start, end = float(rc["start_x_m"]), length - float(rc["end_margin_m"])
        right = flat_track(z_flat, start, end, y - trailer.track_m)
        left = road_surface(ext.grid(grid, segments, y), mu=ext.mu(segments, DEFAULT_MU))
        series, meta = simulate_trailer(left, right, trailer, tyre, speed_kmh, settings, start, end, y,
                                        progress=progress, left_runout=ext.runout(), locked_wheels=locked_wheels)
        meta["flat_track_height_m"] = z_flat
        meta["levelling"] = fit if rc["level"] else None
    meta["tyre_resolution"] = tyre_resolution
    meta["extension"] = None if ext.empty else ext.as_dict()
    meta["segments"] = [dict(s) for s in segments]
    values = series.drop(columns=[c for c in series.columns if c.endswith("_in_contact")]).to_numpy(dtype=float)
    finite = np.isfinite(values).all(axis=1)
    if not finite.all():
        if meta["stable"]:
            raise RuntimeError("a run not flagged unstable produced non-finite samples")
        # An unstable run ends where it diverged: keep what was finite before.
        series = series[np.cumprod(finite).astype(bool)].reset_index(drop=True)
    return series, meta
