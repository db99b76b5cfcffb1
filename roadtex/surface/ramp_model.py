"""Completing ramps that a stereo rig could not measure, from their known geometry.

The smooth painted ramp plates carry almost no texture, so image correlation
fails on them (as it did in the study this project reproduces). Where a ramp
segment is too poorly measured, it is replaced by a plate from the measured
level just before it to the measured level just after it: on the block side
the level of the sett tops, which the plate meets, not of the joints between
them. The result is flagged ``modelled`` in the grid.

A plate is stiff: across the road each of its edges is a straight line, fitted
to the lanes' edge levels (``plate: ruled``), and the plate runs straight from
one edge line to the other. Following every lane's own edge level
(``plate: lanes``) copies the crowns of the block's edge setts along the whole
plate: on the study's trailer block the modelled ramps then leaned across by
20-30 mm/m about the wheel's track where the true plates are level.
This reproduces the study's hand-made smooth ramps on purpose; the diagnosis
stage measures what that assumption costs.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from roadtex.surface.grid import RoadGrid

PLATES = ("ruled", "lanes")
# A straight edge line needs lanes with data spread across the road.
_MIN_EDGE_LANES = 2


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
    """

    surfaces: tuple = ("ramp_plate",)
    min_measured_fraction: float = 0.5
    edge_window_m: float = 0.03
    top_percentile: float = 75.0
    plate: str = "ruled"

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


def _edge_fit(level: np.ndarray, y: np.ndarray) -> tuple[float, float] | None:
    """Offset and cross slope (m/m) of the straight line through a plate edge's lane levels."""
    ok = np.isfinite(level)
    if ok.sum() < _MIN_EDGE_LANES:
        return None
    slope, offset = np.polyfit(y[ok], level[ok], 1)
    return float(offset), float(slope)


def _edge_line(level: np.ndarray, y: np.ndarray) -> np.ndarray:
    """A plate edge's straight line across the road (NaN everywhere if too few lanes have a level)."""
    fit = _edge_fit(level, y)
    return np.full(y.shape, np.nan) if fit is None else fit[0] + fit[1] * y


def complete_ramps(grid: RoadGrid, segments: list[dict], model: RampModel = RampModel()) -> tuple[RoadGrid, list[dict]]:
    """Model poorly measured ramp segments of a grid.

    Parameters
    ----------
    grid : RoadGrid
    segments : list of dict
        The section's segments from the campaign manifest (``name``,
        ``x_start_m``, ``x_end_m``, ``surface``).
    model : RampModel

    Returns
    -------
    grid : RoadGrid
        Copy with ramp segments completed and ``modelled`` set there.
    report : list of dict
        Per ramp segment: measured fraction, whether it was modelled entirely,
        nodes modelled and the plate's end levels.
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
        slopes = [None if f is None else f[1] * 1e3 for f in (_edge_fit(z0, grid.y), _edge_fit(z1, grid.y))]
        if model.plate == "ruled":
            z0, z1 = _edge_line(z0, grid.y), _edge_line(z1, grid.y)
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
            "edge_cross_slope_mm_per_m": slopes,
        })
    out = RoadGrid(z, grid.dx, grid.dy, grid.x0, grid.y0, modelled,
                   {**grid.meta, "ramp_model": dataclasses.asdict(model)})
    return out, report
