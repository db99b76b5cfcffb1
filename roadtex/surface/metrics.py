"""Road metrics of one grid: along-track PSD, radial 2-D PSD, ISO 8608 class, IRI, rms height."""

from __future__ import annotations

import numpy as np
import pandas as pd

from roadtex.surface import iri as iri_mod
from roadtex.surface import iso8608
from roadtex.surface.chunks import column_blocks
from roadtex.surface.grid import RoadGrid
from roadtex.surface.holes import fill_holes
from roadtex.surface.psd import area_psd_radial, profile_psd


def detrended_rms(z: np.ndarray, dx: float, dy: float) -> float:
    """Rms height about the least-squares plane of the valid nodes, in metres."""
    nx, ny = z.shape
    # Normal equations summed over blocks of rows, in centred coordinates (which keep them
    # well conditioned): a least-squares solve on the whole design matrix of a 100 m road
    # at 1 mm would hold 5e7 x 3 floats and their index arrays, about 2 GB.
    xc, yc = 0.5 * (nx - 1) * dx, 0.5 * (ny - 1) * dy
    y = np.arange(ny) * dy - yc
    ata = np.zeros((3, 3))
    atb = np.zeros(3)
    rows = column_blocks(ny, nx)
    for block in rows:
        zb = z[block]
        ok = np.isfinite(zb)
        ix, iy = np.nonzero(ok)
        a = np.column_stack([np.ones(ix.size), (ix + block.start) * dx - xc, y[iy]])
        ata += a.T @ a
        atb += a.T @ zb[ok]
    # lstsq, not solve: a one-lane grid has no lateral slope to fit.
    coef = np.linalg.lstsq(ata, atb, rcond=None)[0]
    sq, n = 0.0, 0
    for block in rows:
        zb = z[block]
        ok = np.isfinite(zb)
        ix, iy = np.nonzero(ok)
        r = zb[ok] - (coef[0] + coef[1] * ((ix + block.start) * dx - xc) + coef[2] * y[iy])
        sq += float(r @ r)
        n += r.size
    return float(np.sqrt(sq / n)) if n else float("nan")


def road_metrics(grid: RoadGrid, psd_cfg: dict, iri_cfg: dict) -> tuple[pd.DataFrame, pd.DataFrame, dict]:
    """PSD tables and a metrics dict for one road grid.

    Parameters
    ----------
    grid : RoadGrid
    psd_cfg : dict
        ``segment_length_m`` (None = whole profile), ``window``,
        ``iso_band_cpm``, ``radial_bins``, ``radial_tile_length_m`` (None = whole grid).
    iri_cfg : dict
        ``speed_kmh``, ``max_gap_mm``.

    Returns
    -------
    psd : DataFrame
        ``n_cpm``, ``gd_m3``: one-sided along-track displacement PSD averaged
        over lanes (Welch), sum(gd) * dn = height variance.
    psd2d : DataFrame
        ``q_radpm``, ``c_m4``: radially averaged isotropic PSD (Persson),
        h_rms^2 = 2 pi * integral q C dq.
    metrics : dict
        JSON-ready summary (see docs/road.md).
    """
    seg = psd_cfg.get("segment_length_m")
    # A Welch segment cannot be longer than the road; fall back to the whole profile.
    if seg is not None and seg >= grid.length:
        seg = None
    # Scattered dropouts filled with a plane would lift the short-wave tail of the 2-D
    # spectrum; interpolating them first keeps it (the filled fraction is reported).
    z_filled, n_filled = fill_holes(grid.z, copy=False)  # only read below
    try:
        n, g, info = profile_psd(grid.z, grid.dx, segment_length=seg, window=psd_cfg["window"])
        psd_filled = False
    except ValueError:
        # Holes longer than the PSD bridges in every lane (a stereo grid's untextured
        # patches): take the spectrum of the interpolated grid and say so.
        n, g, info = profile_psd(z_filled, grid.dx, segment_length=seg, window=psd_cfg["window"])
        psd_filled = True
    try:
        cls = iso8608.classify_profile_psd(n, g, band_cpm=tuple(psd_cfg["iso_band_cpm"]))
        iso_note = ""
    except ValueError as exc:
        # A road too short for the ISO band is still a road: report it unclassified, say why.
        cls = {"gd0_m3": None, "iso_class": None, "waviness": None, "gd0_free_m3": None,
               "band_cpm": (None, None), "n_points": 0}
        iso_note = str(exc)
    q, c, info2 = area_psd_radial(z_filled, grid.dx, grid.dy, window=psd_cfg["window"],
                                  nbins=psd_cfg["radial_bins"], spacing="log",
                                  tile_length=psd_cfg.get("radial_tile_length_m"))
    lanes = iri_mod.iri_lanes(grid.z, grid.dx, max_gap_m=iri_cfg["max_gap_mm"] * 1e-3,
                              speed_kmh=iri_cfg["speed_kmh"])
    iri_filled = False
    if not np.isfinite(lanes).any():
        # Every lane has a longer hole (a stereo grid's joints): the golden car runs on
        # the interpolated grid, as it would bridge a joint with its 250 mm base anyway.
        lanes = iri_mod.iri_lanes(z_filled, grid.dx, speed_kmh=iri_cfg["speed_kmh"])
        iri_filled = True
    valid_iri = lanes[np.isfinite(lanes)]
    metrics = {
        "section": grid.meta.get("section"),
        "source": grid.meta.get("source"),
        "subsample_method": grid.meta.get("subsample_method", "none"),
        "dx_mm": grid.dx * 1e3,
        "dy_mm": grid.dy * 1e3,
        "nx": grid.shape[0],
        "ny": grid.shape[1],
        "length_m": grid.length,
        "width_m": grid.width,
        "missing_fraction": grid.missing_fraction,
        "modelled_fraction": grid.modelled_fraction,
        "rms_height_mm": detrended_rms(grid.z, grid.dx, grid.dy) * 1e3,
        "gd0_m3": cls["gd0_m3"],
        "iso_class": cls["iso_class"],
        "waviness": cls["waviness"],
        "gd0_free_m3": cls["gd0_free_m3"],
        "iso_band_cpm": list(cls["band_cpm"]),
        "iso_fit_points": cls["n_points"],
        "iso_note": iso_note,
        "psd_segment_length_m": seg,
        "psd_lanes_used": info["lanes_used"],
        "psd_on_filled_grid": psd_filled,
        "iri_speed_kmh": iri_cfg["speed_kmh"],
        "iri_mean_m_per_km": float(valid_iri.mean()) if valid_iri.size else None,
        "iri_min_m_per_km": float(valid_iri.min()) if valid_iri.size else None,
        "iri_max_m_per_km": float(valid_iri.max()) if valid_iri.size else None,
        "iri_lanes_used": int(valid_iri.size),
        "iri_on_filled_grid": iri_filled,
        "iri_short_profile": bool(grid.length < iri_mod.GOLDEN_CAR.init_length_m),
        "h_rms_2d_mm": float(np.sqrt(info2["h_rms2_m2"]) * 1e3),
        "psd2d_tiles": info2["tiles"],
        "psd2d_tile_length_m": (info2["tile_nx"] - 1) * grid.dx,
        "psd2d_filled_fraction": n_filled / grid.z.size,
    }
    return (pd.DataFrame({"n_cpm": n, "gd_m3": g}), pd.DataFrame({"q_radpm": q, "c_m4": c}), metrics)
