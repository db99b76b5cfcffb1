"""The micro-texture bench's measurements, read from a campaign for the friction stage.

Every function takes a :class:`roadtex.campaign.manifest.Campaign` (a user's
or a generated one; nothing here knows the virtual site) and returns the
processed inputs of one friction rule, reading each file with its strict
reader, so a bad file fails with an :class:`~roadtex.errors.InputError`
naming it.
"""

from __future__ import annotations

import math

import numpy as np
import pandas as pd

from roadtex.errors import InputError
from roadtex.friction import force_table, imprint, rubber, thermal
from roadtex.friction.experiment import DragLog
from roadtex.friction.scan import DRAG_STEP_M

__all__ = ["AREA_COLUMNS", "TEMPERATURE_COLUMNS", "block_and_line", "calibration_series", "check_drag_line",
           "contact_areas", "drag_logs", "hysteresis_logs", "hysteresis_test", "run_temperatures"]

AREA_COLUMNS = ("measurement", "displacement_mm", "contact_area_m2", "scale_m_per_px")
TEMPERATURE_COLUMNS = ("run", "surface", "displacement_mm", "speed_m_min", "repeat", "T_before_C", "T_after_C",
                       "rise_K", "extrapolated")
MM = 1e-3
# Drag runs of one surface must share the footprint and drag line to this tolerance
# (positions are written to 1 nm): one scan window geometry serves them all.
_GEOMETRY_TOL_M = 1e-6


def drag_logs(campaign, surface: str) -> list[DragLog]:
    """Every drag run on a surface, its log read and checked against its stated rate."""
    runs = campaign.drag_runs(surface)
    if not runs:
        raise InputError(campaign.manifest_path, "measurements", f"no force_table drag run on surface {surface!r}")
    out = []
    for m in runs:
        md = m.metadata
        df = force_table.read_force_log(m.path, sample_rate_Hz=float(md["sample_rate_Hz"]))
        origin = md.get("table_origin")
        if origin is not None:
            origin = force_table.TableOrigin.from_metadata(origin, campaign.manifest_path)
        out.append(DragLog(m.id, df, surface, float(md["displacement_mm"]), float(md["speed_m_min"]),
                           int(md.get("repeat", 1)), origin))
    return out


def block_and_line(campaign, surface: str) -> dict:
    """Tread-block footprint and drag line shared by a surface's runs, in m.

    Raises
    ------
    InputError
        When runs of one surface disagree (one scan window cannot serve them).
    """
    runs = campaign.drag_runs(surface)
    if not runs:
        raise InputError(campaign.manifest_path, "measurements", f"no force_table drag run on surface {surface!r}")
    first = None
    for m in runs:
        md = m.metadata
        g = {"block_length_m": float(md["block_length_mm"]) * MM, "block_width_m": float(md["block_width_mm"]) * MM,
             "block_height_m": float(md["block_height_mm"]) * MM, "x_start_m": float(md["drag_line"]["x_start_m"]),
             "x_end_m": float(md["drag_line"]["x_end_m"]), "y_m": float(md["drag_line"]["y_m"]),
             "ambient_C": md.get("ambient_C")}
        if first is None:
            first = dict(g, run=m.id)
            continue
        for k, v in g.items():
            if k != "ambient_C" and abs(v - first[k]) > _GEOMETRY_TOL_M:
                raise InputError(campaign.manifest_path, f"{m.id}.metadata",
                                 f"{k} = {v:g} differs from {first[k]:g} of {runs[0].id}: the drag runs of one "
                                 f"surface must share the block and the drag line")
    return first


def hysteresis_test(campaign) -> dict:
    """The hysteresis test's geometry (shared by its runs), SI."""
    runs = campaign.hysteresis_runs()
    if not runs:
        raise InputError(campaign.manifest_path, "measurements", "no rubber_rig hysteresis test")
    keys = ("amplitude_mm", "compression_mm", "block_height_mm")
    first = runs[0].metadata
    for m in runs[1:]:
        for k in keys:
            if not math.isclose(float(m.metadata[k]), float(first[k]), rel_tol=1e-9):
                raise InputError(campaign.manifest_path, f"{m.id}.metadata.{k}",
                                 f"{m.metadata[k]} differs from {first[k]} of {runs[0].id}; one test geometry is "
                                 "expected")
    motions = {m.metadata.get("motion", "triangular") for m in runs}
    if len(motions) > 1:
        raise InputError(campaign.manifest_path, "metadata.motion", f"mixed motions {sorted(motions)}")
    return {"amplitude_m": float(first["amplitude_mm"]) * MM, "compression_m": float(first["compression_mm"]) * MM,
            "thickness_m": float(first["block_height_mm"]) * MM, "motion": motions.pop()}


def hysteresis_logs(campaign) -> list[tuple[pd.DataFrame, float]]:
    """``(log, speed_m_min)`` of every hysteresis run."""
    return [(rubber.read_hysteresis_log(m.path), float(m.metadata["speed_m_min"]))
            for m in campaign.hysteresis_runs()]


def contact_areas(campaign) -> pd.DataFrame:
    """Imprint contact area per displacement (:data:`AREA_COLUMNS`), displacements ascending."""
    rows = []
    for m in campaign.imprints():
        meas = imprint.measure_imprint(m.path, float(m.metadata["scale_line_length_mm"]) * MM)
        rows.append({"measurement": m.id, "displacement_mm": float(m.metadata["displacement_mm"]),
                     "contact_area_m2": meas.area_m2, "scale_m_per_px": meas.m_per_px})
    if not rows:
        raise InputError(campaign.manifest_path, "measurements", "no imprint_camera imprint: the contact area "
                                                                  "(and so the nominal pressure) is unknown")
    out = pd.DataFrame(rows, columns=list(AREA_COLUMNS)).sort_values("displacement_mm", ignore_index=True)
    if out["displacement_mm"].duplicated().any():
        raise InputError(campaign.manifest_path, "imprints", "two imprints at one displacement")
    return out


def calibration_series(campaign) -> tuple[pd.DataFrame, dict]:
    """The thermal calibration pairs and the manifest record's metadata."""
    m = campaign.thermal_calibration()
    if m is None:
        raise InputError(campaign.manifest_path, "measurements", "no thermal_camera calibration series")
    return thermal.read_calibration_series(m.path, m.metadata["region_px"]), dict(m.metadata)


def run_temperatures(campaign, fit: thermal.CalibrationFit) -> pd.DataFrame:
    """Block mean temperature before and after every drag run (:data:`TEMPERATURE_COLUMNS`).

    Runs without frames get NaN; ``extrapolated`` flags frames with counts
    outside the calibrated range.
    """
    rows = []
    for m in campaign.drag_runs():
        frames = campaign.thermal_frames(m.id)
        row = {"run": m.id, "surface": m.metadata["surface"], "displacement_mm": float(m.metadata["displacement_mm"]),
               "speed_m_min": float(m.metadata["speed_m_min"]), "repeat": int(m.metadata.get("repeat", 1)),
               "T_before_C": np.nan, "T_after_C": np.nan, "extrapolated": False}
        for which, f in frames.items():
            region = f.metadata.get("block_region_px")
            if region is None:
                raise InputError(campaign.manifest_path, f"{f.id}.metadata.block_region_px",
                                 "required: the block's pixels to average over (no automatic segmentation)")
            counts = thermal.read_lepton_frame(f.path)
            try:
                mask = thermal.rectangle_mask(region, counts.shape)
            except ValueError as err:
                raise InputError(campaign.manifest_path, f"{f.id}.metadata.block_region_px", str(err)) from err
            row["extrapolated"] |= bool(fit.extrapolated(counts[mask]))
            row[f"T_{which}_C"] = thermal.mean_temperature(counts, mask, fit)
        row["rise_K"] = row["T_after_C"] - row["T_before_C"]
        rows.append(row)
    return pd.DataFrame(rows, columns=list(TEMPERATURE_COLUMNS))


def check_drag_line(campaign, surface: str, scan, geometry: dict) -> None:
    """The block's path along the drag line must lie on the scan (same frame), else InputError.

    Estimates sit at window centres in the scan's frame and experiments at CNC
    positions on the drag line; a line outside the scan (a scan file without
    its origin, a wrong ``y_m``) would silently leave nothing to compare.
    """
    half_l, half_w = 0.5 * geometry["block_length_m"], 0.5 * geometry["block_width_m"]
    x_lo, x_hi = scan.x0_m + half_l, scan.x0_m + (scan.shape[0] - 1) * scan.dx_m - half_l
    y_lo, y_hi = scan.y0_m + half_w, scan.y0_m + (scan.shape[1] - 1) * scan.dy_m - half_w
    field = f"{geometry['run']}.metadata.drag_line"
    # Slack of one drag step (or two scan steps): window centres snap to grid rows and a
    # resampled grid ends up to a step short of the scanned length; the check is for a
    # line in another frame, not for the last position.
    slack_x = max(2.0 * scan.dx_m, DRAG_STEP_M)
    if geometry["x_start_m"] < x_lo - slack_x or geometry["x_end_m"] > x_hi + slack_x:
        raise InputError(campaign.manifest_path, field,
                         f"the block centre runs {geometry['x_start_m']:.6g}..{geometry['x_end_m']:.6g} m, but the "
                         f"{surface} scan only holds a {2 * half_l * 1e3:g} mm block centred in "
                         f"{x_lo:.6g}..{x_hi:.6g} m (scan and drag line must share the section's frame)")
    if not (y_lo - scan.dy_m <= geometry["y_m"] <= y_hi + scan.dy_m):
        raise InputError(campaign.manifest_path, f"{field}.y_m",
                         f"{geometry['y_m']:.6g} m puts the {2 * half_w * 1e3:g} mm wide block off the {surface} "
                         f"scan, whose block centres span y {y_lo:.6g}..{y_hi:.6g} m")
