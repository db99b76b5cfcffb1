"""OpenCRG import and export through pyopencrg.

Import returns the heights *as stored* (no OpenCRG modifiers applied): the
absolute elevation grid + reference-line elevation + banking, in road
coordinates (u along the reference line, v positive to the left). A curved
reference line is kept as road coordinates; its smallest radius is recorded in
the metadata because texture analysis works in (u, v).

Export writes an explicit, empty ``$ROAD_CRG_MODS`` block. Without one, the ASAM
C library applies OpenCRG's default modifiers (reference line moved to the
origin, border NaNs replaced), so different tools would see different roads;
with an empty block every reader sees exactly the stored grid. Holes can be
filled before export (``fill_holes``) because simulation tools do not all
accept NaN inside the grid.
"""

from __future__ import annotations

import re
import warnings
from pathlib import Path

import numpy as np

from roadtex.errors import InputError
from roadtex.surface.grid import RoadGrid
from roadtex.surface.holes import fill_holes as _fill_holes

# A relative tolerance on the lateral step: OpenCRG stores v limits and an increment in
# ASCII, so a uniform grid comes back with rounding noise of this order.
_V_UNIFORM_RTOL = 1e-6
_TIMESTAMP = re.compile(rb"(\* written by pyopencrg [^\n]*?) at \d{4}-\d\d-\d\d \d\d:\d\d:\d\d")


def read_crg(path: str | Path, section: str | None = None) -> RoadGrid:
    """Read an OpenCRG file into a :class:`RoadGrid`.

    Parameters
    ----------
    path : path-like
        KRBI, KDBI, LRFI or LDFI file.
    section : str, optional
        Section name recorded in the metadata.

    Raises
    ------
    InputError
        If the file is missing, damaged (truncated, wrong size, bad header) or
        not a regular grid.
    """
    import pyopencrg

    path = Path(path)
    if not path.is_file():
        raise InputError(path, "file", "does not exist")
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            road = pyopencrg.read(str(path), apply_mods=False, check=True)
    except Exception as exc:  # pyopencrg raises several types for damaged files
        raise InputError(path, "OpenCRG data", f"not a valid OpenCRG file: {exc}") from exc
    if road.read_errors:
        raise InputError(path, "OpenCRG data", "; ".join(map(str, road.read_errors)))
    v = np.asarray(road.v, dtype=np.float64)
    dv = np.diff(v)
    if not np.allclose(dv, dv[0], rtol=_V_UNIFORM_RTOL, atol=0):
        raise InputError(path, "long_section_v", "long sections are not evenly spaced; expected a regular grid")
    z = road.surface_z()
    if np.isnan(z).all():
        raise InputError(path, "OpenCRG data", "holds no valid elevation")
    curvature = np.asarray(road.curvature, dtype=np.float64)
    kmax = float(np.nanmax(np.abs(curvature))) if curvature.size else 0.0
    meta = {
        "section": section or path.stem,
        "source": str(path),
        "source_format": "opencrg",
        "reference_line_straight": bool(road.is_straight),
        "reference_line_min_radius_m": (1.0 / kmax) if kmax > 0 else None,
        "crg_modifiers_in_file": road.mods is not None,
    }
    return RoadGrid(z, float(road.u_inc), float(dv.mean()), float(road.u_start), float(v[0]), None, meta)


def write_crg(grid: RoadGrid, path: str | Path, fill_holes: bool = True, comments: list[str] | None = None) -> dict:
    """Write a grid as an OpenCRG KRBI file with a straight reference line.

    Parameters
    ----------
    grid : RoadGrid
        Heights in metres.
    path : path-like
        Output file.
    fill_holes : bool
        Fill NaN holes first (see :func:`roadtex.surface.holes.fill_holes`).
    comments : list of str, optional
        Lines for the ``$CT`` block.

    Returns
    -------
    dict
        ``{"filled_cells": int}``: how many holes were filled.
    """
    import pyopencrg

    z = grid.z
    filled = 0
    if fill_holes and np.isnan(z).any():
        z, filled = _fill_holes(z)
    v = grid.y0 + grid.dy * np.arange(z.shape[1])
    road = pyopencrg.CrgRoad(z, u_inc=grid.dx, v=v, u_start=grid.x0, comments=comments or [])
    road.mods = {}  # explicit empty block: every reader sees the stored grid
    path = Path(path)
    road.save(str(path), fmt="KRBI")
    _strip_timestamp(path)
    return {"filled_cells": int(filled)}


def _strip_timestamp(path: Path) -> None:
    # pyopencrg stamps the wall-clock time into the header; a re-run must give the same
    # bytes, so replace it by a marker of the same length (the header layout stays intact).
    data = path.read_bytes()

    def repl(m: re.Match) -> bytes:
        stamp_len = len(m.group(0)) - len(m.group(1))
        return m.group(1) + b" (no time)".ljust(stamp_len)

    new = _TIMESTAMP.sub(repl, data, count=1)
    if new != data:
        path.write_bytes(new)
