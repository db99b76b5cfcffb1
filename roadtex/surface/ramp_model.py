"""Completing ramps that a stereo rig could not measure, from their known geometry.

The smooth painted ramp plates carry almost no texture, so image correlation
fails on them (as it did in the study this project reproduces). Where a ramp
segment is too poorly measured, it is replaced by a plate from the measured
level just before it to the measured level just after it: on the block side
the level of the sett tops, which the plate meets, not of the joints between
them. The result is flagged ``modelled`` in the grid.

A plate is stiff: across the road each of its edges is a straight line, fitted
to the lanes' edge levels (``plate: ruled``), and the plate runs straight from
one edge line to the other. Where the layout states the segment's lean across
(``cross_slope_m_per_m``, a spirit-level figure), both lines have that slope
and only their heights are fitted: the plate then meets a block edge that
leans otherwise with a step, as a level plate laid against it does.
Following every lane's own edge level (``plate: lanes``) copies the crowns of
the block's edge setts along the whole plate (docs/stereo.md measures what
that made of the study's ramps). A ruled
plate is only drawn across the lanes where both edges have levels; with too
little of the road's width measured at an edge it falls back to lanes.
This reproduces the study's hand-made smooth ramps on purpose; the diagnosis
stage measures what that assumption costs.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from roadtex.surface.grid import RoadGrid

PLATES = ("ruled", "lanes")


@dataclasses.dataclass(frozen=True)
class RampModel:
    """Parameters of the ramp completion.

    Attributes
    ----------
    surfaces : tuple of str
        Segment surfaces treated as ramps.
    min_measured_fraction : float
        A ramp segment measured on less than this fraction of its nodes is
        modelled entirely; otherwise only its holes are filled.
    edge_window_m : float
        Length of measured road on each side used to find the levels the plate joins.
    top_percentile : float
        Percentile of the heights in an edge window taken as its level (a high
        percentile finds the sett tops on a paving edge and is the plain level on a floor).
    plate : {"ruled", "lanes"}
        ``ruled``: each edge a straight line across the road (least squares
        over the lanes with data), the plate straight between them; ``lanes``:
        every lane straight between its own edge levels.
    min_edge_span_m : float
        A ruled edge needs lane levels spanning at least this across the
        road (a short span leaves its cross slope to a few lanes' noise);
        otherwise the segment is modelled lane by lane.
    """

    surfaces: tuple = ("ramp_plate",)
    min_measured_fraction: float = 0.5
    edge_window_m: float = 0.03
    top_percentile: float = 75.0
    plate: str = "ruled"
    min_edge_span_m: float = 0.1

    def __post_init__(self):
        if self.plate not in PLATES:
            raise ValueError(f"ramp model plate must be one of {PLATES}, not {self.plate!r}")


def _edge_level(z: np.ndarray, sel: np.ndarray, percentile: float) -> np.ndarray:
    """Per-lane level of the rows ``sel``; NaN for lanes without data there."""
    block = z[sel]
    out = np.full(z.shape[1], np.nan)
    ok = np.isfinite(block).any(axis=0)
    if ok.any():
        out[ok] = np.nanpercentile(block[:, ok], percentile, axis=0)
    return out


def _edge_fit(level: np.ndarray, y: np.ndarray, min_span_m: float,
              slope: float | None = None) -> tuple[float, float, float, float] | None:
    """Offset and cross slope (m/m) of the straight line through a plate edge's lane levels, and the
    span of lanes it rests on (y from, to); None when those lanes span less than ``min_span_m``.
    With ``slope`` (the layout's) only the offset is fitted."""
    ok = np.isfinite(level)
    if not ok.any() or np.ptp(y[ok]) < min_span_m:
        return None
    if slope is None:
        slope, offset = np.polyfit(y[ok], level[ok], 1)
    else:
        offset = float(np.mean(level[ok] - slope * y[ok]))
    return float(offset), float(slope), float(y[ok].min()), float(y[ok].max())


def complete_ramps(grid: RoadGrid, segments: list[dict], model: RampModel = RampModel()) -> tuple[RoadGrid, list[dict]]:
    """Model poorly measured ramp segments of a grid.

    Parameters
    ----------
    grid : RoadGrid
    segments : list of dict
        The section's segments from the campaign manifest (``name``,
        ``x_start_m``, ``x_end_m``, ``surface``, optional
        ``cross_slope_m_per_m``).
    model : RampModel

    Returns
    -------
    grid : RoadGrid
        Copy with ramp segments completed and ``modelled`` set there.
    report : list of dict
        Per ramp segment: measured fraction, whether it was modelled entirely,
        nodes modelled, the plate's end levels, the plate drawn (``ruled`` or
        ``lanes``), whether the layout's lean was used (``cross_slope_stated``)
        and the cross slopes of its two edge lines (``edge_cross_slope_mm_per_m``,
        None for an edge too narrowly measured).
    """
    z = grid.z.copy()
    modelled = grid.modelled.copy()
    x = grid.x
    report = []
    for seg in segments:
        if seg["surface"] not in model.surfaces:
            continue
        inside = (x >= seg["x_start_m"]) & (x < seg["x_end_m"])
        if not inside.any():
            continue
        measured = float(np.isfinite(z[inside]).mean())
        whole = measured < model.min_measured_fraction
        before = (x >= seg["x_start_m"] - model.edge_window_m) & (x < seg["x_start_m"])
        after = (x >= seg["x_end_m"]) & (x < seg["x_end_m"] + model.edge_window_m)
        z0 = _edge_level(z, before, model.top_percentile)
        z1 = _edge_level(z, after, model.top_percentile)
        # The edges' cross slopes are reported either way: a lean of the plate is what the
        # wheel's overturning moment feels.
        # A lean the layout states (a spirit level on the plate) is the plate's; only where the
        # layout is silent does the plate take the lean of the edges it meets.
        stated = seg.get("cross_slope_m_per_m")
        fits = [_edge_fit(z0, grid.y, model.min_edge_span_m, stated),
                _edge_fit(z1, grid.y, model.min_edge_span_m, stated)]
        plate_used = model.plate if all(f is not None for f in fits) else "lanes"
        if plate_used == "ruled":
            # Only across the lanes both edge lines rest on: beyond them the plate would be a guess.
            lo, hi = max(fits[0][2], fits[1][2]), min(fits[0][3], fits[1][3])
            span = (grid.y >= lo) & (grid.y <= hi)
            z0, z1 = (np.where(span, f[0] + f[1] * grid.y, np.nan) for f in fits)
        s = (x[inside] - seg["x_start_m"]) / (seg["x_end_m"] - seg["x_start_m"])
        plate = z0[None, :] + s[:, None] * (z1 - z0)[None, :]
        target = np.ones_like(z[inside], dtype=bool) if whole else ~np.isfinite(z[inside])
        target &= np.isfinite(plate)
        block = z[inside]
        block[target] = plate[target]
        z[inside] = block
        mblock = modelled[inside]
        mblock[target] = True
        modelled[inside] = mblock
        report.append({
            "segment": seg["name"], "measured_fraction": measured, "modelled_entirely": bool(whole),
            "nodes_modelled": int(target.sum()),
            "level_start_m": float(np.nanmedian(z0)) if np.isfinite(z0).any() else None,
            "level_end_m": float(np.nanmedian(z1)) if np.isfinite(z1).any() else None,
            "plate": plate_used,
            "cross_slope_stated": stated is not None and plate_used == "ruled",
            "edge_cross_slope_mm_per_m": [None if f is None else f[1] * 1e3 for f in fits],
        })
    out = RoadGrid(z, grid.dx, grid.dy, grid.x0, grid.y0, modelled,
                   {**grid.meta, "ramp_model": dataclasses.asdict(model)})
    return out, report
