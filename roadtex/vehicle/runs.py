"""One vehicle run: road, vehicle and tyres from parameters, driven, recorded.

A run is what one workflow job does: the quarter car over a road grid, or the
trailer with its left wheel over a road grid and its right wheel on a flat
track, at one speed and one tyre resolution. The result is a time series in
the run-series format (docs/formats.md) and a metadata record.

Time step
---------
Every run is recorded at ``output_rate_Hz`` (2 kHz, the rate of the thesis's
simulations and wheel-force transducers). The physics step is that output
period divided into as many sub-steps as keep the wheel's travel per step at
or below ``max_travel_per_step_mm`` (pybullet holds a force over its step:
../shared/notes/pybullet.md); an output sample is the mean of its sub-steps,
a box filter that keeps what the sub-steps resolve from aliasing into the
2 kHz record.
"""

from __future__ import annotations

import dataclasses
import math
import time

import numpy as np
import pandas as pd

from roadtex.surface.grid import RoadGrid
from roadtex.surface.holes import fill_holes
from roadtex.vehicle.contact import TyreOnRoad
from roadtex.vehicle.quarter_car import QuarterCar, QuarterCarParams
from roadtex.vehicle.road_surface import RoadSurface
from roadtex.vehicle.runout import RadialRunout, RunoutTyre
from roadtex.vehicle.trailer import WHEELS, Trailer, TrailerParams
from roadtex.vehicle.tyre import Tyre, TyreParams

WFT_CHANNELS = ("fx_N", "fy_N", "fz_N", "mx_N_m", "my_N_m", "mz_N_m")
QUARTER_CAR_WHEEL = "wheel"
# The trailer's right wheel rolls on a level track; its grid only needs to cover
# the wheel's path (exact at any step for a plane).
_FLAT_TRACK_STEP_M = 0.01
_FLAT_TRACK_HALF_WIDTH_M = 0.4
_FLAT_TRACK_MARGIN_M = 1.0


@dataclasses.dataclass(frozen=True)
class SimulationSettings:
    """Numerical settings shared by all runs.

    Attributes
    ----------
    output_rate_Hz : float
        Rate of the recorded series.
    max_travel_per_step_mm : float
        Largest wheel travel per physics step.
    min_substeps : int
        At least this many physics steps per output sample (more for a
        reference-fidelity run).
    max_suspension_travel_m : float
        A suspension moving further from its static position marks the run unstable.
    max_tilt_deg : float
        Trailer body roll or pitch beyond this marks the run unstable.
    max_hitch_error_mm : float
        Hitch opening beyond this marks the run unstable.
    """

    output_rate_Hz: float = 2000.0
    max_travel_per_step_mm: float = 1.0
    min_substeps: int = 1
    max_suspension_travel_m: float = 0.15
    max_tilt_deg: float = 30.0
    max_hitch_error_mm: float = 10.0

    def __post_init__(self):
        for f in dataclasses.fields(self):
            v = getattr(self, f.name)
            if not (isinstance(v, (int, float)) and math.isfinite(v) and v > 0):
                raise ValueError(f"simulation setting {f.name} must be a number > 0, got {v!r}")
        if int(self.min_substeps) != self.min_substeps:
            raise ValueError(f"simulation setting min_substeps must be an integer, got {self.min_substeps}")

    @classmethod
    def from_config(cls, cfg: dict) -> "SimulationSettings":
        names = {f.name for f in dataclasses.fields(cls)}
        unknown = [k for k in cfg if k not in names]
        if unknown:
            raise ValueError(f"unknown simulation setting {unknown[0]!r}; expected one of {sorted(names)}")
        return cls(**cfg)

    def substeps(self, speed_m_s: float) -> tuple[int, float]:
        """Physics steps per output sample and the physics step (s) at a speed."""
        period = 1.0 / self.output_rate_Hz
        n = max(int(self.min_substeps), math.ceil(speed_m_s * period / (self.max_travel_per_step_mm * 1e-3) - 1e-9))
        return n, period / n


def road_surface(grid: RoadGrid, mu=1.0) -> RoadSurface:
    """The road of a grid as the tyre reads it; holes filled along, then across the track.

    A grid without holes is read as it is (the surface never writes to its heights): a copy of
    a 100 m road at 1 mm would be 400 MB more in a quarter-car run.
    """
    z, _ = fill_holes(grid.z, copy=False)
    return RoadSurface(grid.with_z(z), mu=mu)


def _segment_rows(grid: RoadGrid, segments: list[dict], surfaces) -> np.ndarray:
    chosen = [s for s in segments if s["surface"] in set(surfaces)]
    if not chosen:
        raise ValueError(f"no segment of the section has a surface in {list(surfaces)}; "
                         f"segments: {[(s['name'], s['surface']) for s in segments]}")
    x = grid.x
    rows = np.zeros(x.size, dtype=bool)
    for s in chosen:
        rows |= (x >= s["x_start_m"]) & (x <= s["x_end_m"])
    return rows


def level_on_segments(grid: RoadGrid, segments: list[dict], surfaces) -> tuple[RoadGrid, dict]:
    """The grid with the plane through its segments of ``surfaces`` made level.

    A block with ramps stands on a level floor; a measured road that tilts there
    (registration drift over ramps the rig could not see, a rig that was not level)
    would make the trailer climb or roll where it does not. A least-squares plane
    ``z = a + b x + c y`` is fitted to the measured nodes of those segments and its
    slopes removed (the mean height is kept).

    Returns
    -------
    grid : RoadGrid
    fit : dict
        ``slope_x``, ``slope_y`` removed (dimensionless) and ``rms_residual_m`` of the floor about the plane.
    """
    rows = _segment_rows(grid, segments, surfaces)
    xx, yy = np.meshgrid(grid.x, grid.y, indexing="ij")
    sel = rows[:, None] & np.isfinite(grid.z)
    if np.count_nonzero(sel) < 3:
        raise ValueError(f"the segments of surfaces {list(surfaces)} hold fewer than 3 measured heights")
    x, y, z = xx[sel], yy[sel], grid.z[sel]
    a = np.column_stack([np.ones_like(x), x - x.mean(), y - y.mean()])
    coef, *_ = np.linalg.lstsq(a, z, rcond=None)
    resid = z - a @ coef
    tilt = coef[1] * (xx - x.mean()) + coef[2] * (yy - y.mean())
    levelled = grid.with_z(grid.z - tilt, levelled_on=list(surfaces))
    return levelled, {"slope_x": float(coef[1]), "slope_y": float(coef[2]),
                      "rms_residual_m": float(np.sqrt(np.mean(resid ** 2)))}


def flat_track_height(grid: RoadGrid, segments: list[dict], surfaces) -> float:
    """Height of the level track beside a section: the median measured height over
    its segments whose surface is one of ``surfaces`` (the floor around a block).

    Raises
    ------
    ValueError
        If no segment has such a surface or none of its nodes is measured.
    """
    rows = _segment_rows(grid, segments, surfaces)
    values = grid.z[rows]
    values = values[np.isfinite(values)]
    if values.size == 0:
        raise ValueError(f"the segments of surfaces {list(surfaces)} hold no measured height")
    return float(np.median(values))


def _block_mean(a: np.ndarray, n: int) -> np.ndarray:
    m = (a.shape[0] // n) * n
    return a[:m].reshape((m // n, n) + a.shape[1:]).mean(axis=1)


def _series(time_s, wheels, x, angle, wft, contact, measured_wheel, n_sub) -> pd.DataFrame:
    cols = {"time_s": _block_mean(time_s, n_sub), "distance_m": _block_mean(x[measured_wheel], n_sub)}
    for w in wheels:
        cols[f"{w}_x_m"] = _block_mean(x[w], n_sub)
        forces = _block_mean(wft[w], n_sub)
        for k, ch in enumerate(WFT_CHANNELS):
            cols[f"{w}_{ch}"] = forces[:, k]
        cols[f"{w}_angle_rad"] = _block_mean(angle[w], n_sub)
        # An output sample is in contact only if every sub-step was.
        cols[f"{w}_in_contact"] = _block_mean(contact[w].astype(float), n_sub) == 1.0
    return pd.DataFrame(cols)


def _metadata(**fields) -> dict:
    return {k: (float(v) if isinstance(v, np.floating) else v) for k, v in fields.items()}


def _contact_report(contact: dict, n_sub: int) -> dict:
    return {w: float(1.0 - np.mean(c)) if c.size else 1.0 for w, c in contact.items()}


def simulate_quarter_car(grid: RoadGrid, params: QuarterCarParams, tyre_params: TyreParams, speed_kmh: float,
                         settings: SimulationSettings, start_x_m: float, end_x_m: float, track_y_m: float,
                         progress=None) -> tuple[pd.DataFrame, dict]:
    """Drive the quarter car along ``x`` over ``grid`` from ``start_x_m`` to ``end_x_m``.

    Returns
    -------
    series : DataFrame
        Run-series format (one wheel, named ``wheel``).
    meta : dict
        Stability, timing and step information.
    """
    if speed_kmh <= 0:
        raise ValueError(f"speed_kmh must be > 0, got {speed_kmh}")
    if end_x_m <= start_x_m:
        raise ValueError(f"the run must end ahead of its start: start_x_m={start_x_m}, end_x_m={end_x_m}")
    v = speed_kmh / 3.6
    n_sub, dt = settings.substeps(v)
    road = road_surface(grid)
    tyre = TyreOnRoad(Tyre(tyre_params), road)
    z0 = float(road.height(np.array([start_x_m]), np.array([track_y_m]))[0])
    duration = (end_x_m - start_x_m) / v
    wall = time.perf_counter()
    with QuarterCar(params, tyre, tyre_params.vertical_stiffness_N_per_m, road_height_m=z0, x0_m=start_x_m,
                    y_m=track_y_m) as car:
        run = car.run(v, duration, dt, max_deflection_m=settings.max_suspension_travel_m, progress=progress)
    wall = time.perf_counter() - wall
    w = QUARTER_CAR_WHEEL
    series = _series(run.time_s, (w,), {w: run.x_m}, {w: run.wheel_angle_rad}, {w: run.wft},
                     {w: run.in_contact}, w, n_sub)
    simulated = float(run.time_s.size * dt)
    meta = _metadata(
        vehicle="quarter_car", wheels=[w], measured_wheel=w, speed_kmh=float(speed_kmh), stable=bool(run.stable),
        message=run.message, dt_s=dt, substeps=n_sub, output_rate_Hz=settings.output_rate_Hz,
        simulated_time_s=simulated, wall_time_s=wall, real_time_factor=simulated / wall if wall > 0 else None,
        no_contact_fraction=_contact_report({w: run.in_contact}, n_sub), track_y_m=float(track_y_m),
        out_of_grid_fraction=float(tyre.road.out_of_grid_queries / max(tyre.road.queries, 1)),
        vehicle_parameters=dataclasses.asdict(params), tyre_parameters=dataclasses.asdict(tyre_params))
    return series, meta


def simulate_trailer(left_road: RoadSurface, right_road: RoadSurface, params: TrailerParams, tyre_params: TyreParams,
                     speed_kmh: float, settings: SimulationSettings, start_x_m: float, end_x_m: float,
                     left_track_y_m: float, progress=None, left_runout: RadialRunout | None = None,
                     left_start_angle_rad: float = 0.0, locked_wheels: bool = False) -> tuple[pd.DataFrame, dict]:
    """Tow the trailer with its left wheel on ``left_road`` (along ``left_track_y_m``)
    and its right wheel on ``right_road``; ``start_x_m``/``end_x_m`` refer to the axle.

    The series' ``distance_m`` is the left (measured) wheel's ``x``. ``left_runout``:
    a radial run-out of the left tyre against its wheel angle, which starts at
    ``left_start_angle_rad`` (:mod:`roadtex.vehicle.runout`). ``locked_wheels``:
    both wheels braked to a stop, sliding (the skid test, :meth:`Trailer.run`).
    """
    if speed_kmh <= 0:
        raise ValueError(f"speed_kmh must be > 0, got {speed_kmh}")
    if end_x_m <= start_x_m:
        raise ValueError(f"the run must end ahead of its start: start_x_m={start_x_m}, end_x_m={end_x_m}")
    v = speed_kmh / 3.6
    n_sub, dt = settings.substeps(v)
    roads = {"left": left_road, "right": right_road}
    tyres = {w: TyreOnRoad(Tyre(tyre_params), roads[w]) for w in WHEELS}
    if left_runout is not None:
        tyres["left"] = RunoutTyre(tyres["left"], left_runout, left_start_angle_rad)
    ys = {"left": left_track_y_m, "right": left_track_y_m - params.track_m}
    ground = {w: float(tyres[w].road.height(np.array([start_x_m]), np.array([ys[w]]))[0]) for w in WHEELS}
    if left_runout is not None:
        # Start where the rolling wheel would be: lifted by its radius change at the start angle
        # (placed as round, the tyre would start with that much extra deflection and ring).
        ground["left"] += float(left_runout.radius_change_m(left_start_angle_rad))
    duration = (end_x_m - start_x_m) / v
    wall = time.perf_counter()
    with Trailer(params, tyres, tyre_params.vertical_stiffness_N_per_m, start_x_m, left_track_y_m, ground) as tr:
        run = tr.run(v, duration, dt, max_travel_m=settings.max_suspension_travel_m,
                     max_tilt_rad=math.radians(settings.max_tilt_deg),
                     max_hitch_error_m=settings.max_hitch_error_mm * 1e-3, progress=progress,
                     wheel_start_angle_rad={"left": float(left_start_angle_rad)}, locked_wheels=bool(locked_wheels))
    wall = time.perf_counter() - wall
    series = _series(run.time_s, WHEELS, run.wheel_x_m, run.wheel_angle_rad, run.wft, run.in_contact, "left", n_sub)
    simulated = float(run.time_s.size * dt)
    meta = _metadata(
        vehicle="trailer", wheels=list(WHEELS), measured_wheel="left", speed_kmh=float(speed_kmh),
        stable=bool(run.stable), message=run.message, dt_s=dt, substeps=n_sub,
        output_rate_Hz=settings.output_rate_Hz, simulated_time_s=simulated, wall_time_s=wall,
        real_time_factor=simulated / wall if wall > 0 else None,
        no_contact_fraction=_contact_report(run.in_contact, n_sub), track_y_m=float(left_track_y_m),
        out_of_grid_fraction={w: float(tyres[w].road.out_of_grid_queries / max(tyres[w].road.queries, 1))
                              for w in WHEELS},
        left_runout_m=None if left_runout is None else [list(c) for c in left_runout.coefficients_m],
        left_start_angle_rad=float(left_start_angle_rad), locked_wheels=bool(locked_wheels),
        vehicle_parameters=dataclasses.asdict(params), tyre_parameters=dataclasses.asdict(tyre_params))
    return series, meta


def flat_track(z_m: float, start_x_m: float, end_x_m: float, y_m: float) -> RoadSurface:
    """A level track at height ``z_m`` around the line ``y = y_m`` from ``start_x_m`` to ``end_x_m``."""
    x0 = start_x_m - _FLAT_TRACK_MARGIN_M
    return RoadSurface.flat(end_x_m - start_x_m + 2 * _FLAT_TRACK_MARGIN_M, 2 * _FLAT_TRACK_HALF_WIDTH_M,
                            _FLAT_TRACK_STEP_M, z_m=z_m, x0_m=x0, y0_m=y_m - _FLAT_TRACK_HALF_WIDTH_M)
