"""Micro-texture height scans: reading, levelling, hole filling, top topography, spectra.

The thesis scanned the flat concrete block and two Belgian paving setts with
the joint between them with an Acuity AR700-8 triangulation laser moved by a
CNC on a 0.12 mm grid. This module is the processing side of those scans; it
never imports the virtual site (:mod:`roadtex.site`).

Grid convention
---------------
``z_m[ix, iy]`` with shape ``(nx, ny)``: axis 0 runs along x (the drag
direction of the friction tests) with step ``dx_m``, axis 1 along y with step
``dy_m``; ``z_m[0, 0]`` lies at ``(x0_m, y0_m)`` in the section's frame. NaN
marks a dropout (no height returned). All quantities are SI: heights and
lengths in m, wavevectors in rad/m, PSDs in m^4.

Formats read by :func:`read_scan` (chosen by the file name extension)
--------------------------------------------------------------------
``roadtex_scan_npz`` (``.npz``), the project's own format, written by
:func:`roadtex.site.instruments.laser_scanner.write_scan_npz`. A NumPy
``.npz`` archive (readable with ``allow_pickle=False``) holding:

* ``z_m`` -- float64, shape ``(nx, ny)``, heights in m, NaN = dropout;
* ``dx_m``, ``dy_m`` -- float64 scalars, grid steps in m (> 0);
* ``x0_m``, ``y0_m`` -- float64 scalars, position of ``z_m[0, 0]`` in m;
* ``metadata_json`` -- a string scalar, a JSON object with at least
  ``"format": "roadtex_scan_npz"`` and ``"format_version": 1``; the writer
  adds ``instrument``, ``spot_diameter_m``, ``height_resolution_m``,
  ``noise_rms_m``, ``section`` and the scanned rectangle.

Any format SurfaceTopography reads (X3P, SUR, OPD, DATX, Gwyddion, ...),
recognised by the extensions its readers declare. SurfaceTopography uses one
unit for lengths and heights; both are converted to metres. Masked
(invalid) points become NaN. The origin is the X3P axis offsets when the file
is X3P (ISO 5436-2 stores them in m) and ``(0, 0)`` otherwise.
"""

from __future__ import annotations

import dataclasses
import json
import math
import numbers
import os
import zipfile
from pathlib import Path

import numpy as np
import pandas as pd

from roadtex.errors import InputError
from roadtex.surface import holes, psd

__all__ = [
    "NPZ_ARRAYS", "SCAN_FORMAT", "SCAN_FORMAT_VERSION", "MicroScan", "fill_holes", "level", "read_scan",
    "resample", "top_psd", "top_psd_table", "top_topography", "windows_along",
]

#: Name of the project's own scan format (stored in ``metadata_json["format"]``).
SCAN_FORMAT = "roadtex_scan_npz"
#: Version of that format written and understood here.
SCAN_FORMAT_VERSION = 1
#: Arrays of a ``roadtex_scan_npz`` archive, all required.
NPZ_ARRAYS = ("z_m", "dx_m", "dy_m", "x0_m", "y0_m", "metadata_json")
NPZ_EXTENSION = ".npz"

#: Default relative tolerance on the step against the manifest's expected step. A CNC
#: steps exactly and files store the step to at least 6 digits, so 0.1 % only absorbs
#: rounding; the resolution study's steps (0.144 mm vs 0.120 mm) differ by 20 %.
DEFAULT_STEP_TOLERANCE = 1e-3

#: Fewest points per axis of a usable scan: the shortest segment
#: :mod:`roadtex.surface.psd` computes a spectrum for.
MIN_POINTS_PER_AXIS = psd.MIN_SEGMENT_SAMPLES

#: Default cutting plane of the top topography, in units of the rms height above the
#: mean plane: Sun et al. 2025 (Materials 18, 3643) found 0.5 x rms the most robust
#: over four asphalt surfaces (method of Kanafi and Tuononen 2017).
DEFAULT_CUT_FRACTION_OF_RMS = 0.5

#: Area-fraction corrections of the top-topography PSD (see :func:`top_psd`).
AREA_CORRECTIONS = ("divide", "none")
DEFAULT_AREA_CORRECTION = "divide"

#: Longest dropout run (points) bridged by :func:`fill_holes`: the default of
#: :mod:`roadtex.surface.psd`, 0.6 mm at 0.12 mm, below the shortest texture
#: wavelengths the friction models use from a scan.
DEFAULT_MAX_GAP_POINTS = psd.DEFAULT_MAX_GAP_SAMPLES

#: Step of the tread-block windows along the drag direction, 1 mm (the
#: estimator's along-track resolution asked for by the friction study).
DRAG_STEP_M = 1e-3

# Slack in counting grid points that fit in a length, so that a length that is a whole
# number of steps up to rounding keeps its last point.
_COUNT_SLACK = 1e-9


# ---------------------------------------------------------------------------
# the scan container
# ---------------------------------------------------------------------------


@dataclasses.dataclass(frozen=True, eq=False)
class MicroScan:
    """A micro-texture height map on a regular grid.

    Attributes
    ----------
    z_m : ndarray, shape (nx, ny)
        Heights in m, ``z_m[ix, iy]``; NaN marks dropouts.
    dx_m, dy_m : float
        Grid steps along x (axis 0) and y (axis 1) in m.
    x0_m, y0_m : float
        Position of ``z_m[0, 0]`` in m.
    meta : dict
        Free metadata (instrument, section, processing history).
    """

    z_m: np.ndarray
    dx_m: float
    dy_m: float
    x0_m: float = 0.0
    y0_m: float = 0.0
    meta: dict = dataclasses.field(default_factory=dict)

    @property
    def shape(self) -> tuple[int, int]:
        return tuple(self.z_m.shape)

    @property
    def x_m(self) -> np.ndarray:
        """Node coordinates along x in m."""
        return self.x0_m + np.arange(self.z_m.shape[0]) * self.dx_m

    @property
    def y_m(self) -> np.ndarray:
        """Node coordinates along y in m."""
        return self.y0_m + np.arange(self.z_m.shape[1]) * self.dy_m

    @property
    def valid_fraction(self) -> float:
        """Fraction of nodes with a height."""
        return float(np.isfinite(self.z_m).mean())

    def replace(self, **changes) -> MicroScan:
        """A copy with some fields changed (``meta`` is copied, never shared)."""
        changes.setdefault("meta", dict(self.meta))
        return dataclasses.replace(self, **changes)


# ---------------------------------------------------------------------------
# reading
# ---------------------------------------------------------------------------


def _surface_topography_extensions() -> dict[str, str]:
    """Extension (lower case, no dot) -> SurfaceTopography reader name."""
    from SurfaceTopography.IO import readers

    out = {}
    for reader in readers:
        for ext in getattr(reader, "_file_extensions", None) or ():
            out.setdefault(ext.lower(), reader.__name__)
    return out


def _is_real(value) -> bool:
    return isinstance(value, numbers.Real) and not isinstance(value, bool)


def _npz_scalar(path: Path, name: str, arr: np.ndarray) -> float:
    if arr.size != 1 or arr.dtype.kind not in "fiu":
        raise InputError(path, name, f"must be a single number, got an array of dtype {arr.dtype} and shape "
                                     f"{arr.shape}")
    value = float(arr.reshape(()))
    if not math.isfinite(value):
        raise InputError(path, name, f"must be finite, got {value}")
    return value


def _read_npz(path: Path) -> MicroScan:
    try:
        with np.load(path, allow_pickle=False) as npz:
            missing = [k for k in NPZ_ARRAYS if k not in npz.files]
            if missing:
                raise InputError(path, missing[0], f"missing; a {SCAN_FORMAT} archive holds {', '.join(NPZ_ARRAYS)} "
                                                   f"(found {', '.join(npz.files) or 'nothing'})")
            arrays = {k: npz[k] for k in NPZ_ARRAYS}
    except InputError:
        raise
    except (OSError, ValueError, EOFError, zipfile.BadZipFile) as err:
        raise InputError(path, "file", f"is not a readable {SCAN_FORMAT} (NPZ) archive: {err}") from err

    meta_arr = arrays["metadata_json"]
    if meta_arr.size != 1 or meta_arr.dtype.kind != "U":
        raise InputError(path, "metadata_json", f"must be a single JSON string, got dtype {meta_arr.dtype}")
    try:
        meta = json.loads(str(meta_arr.reshape(())))
    except json.JSONDecodeError as err:
        raise InputError(path, "metadata_json", f"is not valid JSON: {err}") from err
    if not isinstance(meta, dict):
        raise InputError(path, "metadata_json", f"must be a JSON object, got {type(meta).__name__}")
    if meta.get("format") != SCAN_FORMAT:
        raise InputError(path, "metadata_json.format", f"expected {SCAN_FORMAT!r}, got {meta.get('format')!r}")
    version = meta.get("format_version")
    if not (isinstance(version, int) and 1 <= version <= SCAN_FORMAT_VERSION):
        raise InputError(path, "metadata_json.format_version",
                         f"expected an integer from 1 to {SCAN_FORMAT_VERSION}, got {version!r}")

    z = arrays["z_m"]
    if z.ndim != 2 or z.dtype.kind not in "fiu":
        raise InputError(path, "z_m", f"must be a 2-D numeric array (nx, ny), got dtype {z.dtype} and shape "
                                      f"{z.shape}")
    values = {k: _npz_scalar(path, k, arrays[k]) for k in ("dx_m", "dy_m", "x0_m", "y0_m")}
    return MicroScan(z.astype(np.float64), values["dx_m"], values["dy_m"], values["x0_m"], values["y0_m"], meta)


def _x3p_origin(info: dict) -> tuple[float, float]:
    # ISO 5436-2 gives axis offsets in m; any missing piece means the file set none.
    try:
        axes = info["raw_metadata"]["Record1"]["Axes"]
        return float(axes["CX"].get("Offset") or 0.0), float(axes["CY"].get("Offset") or 0.0)
    except (KeyError, TypeError, AttributeError, ValueError):
        return 0.0, 0.0


def _read_surface_topography(path: Path, reader_name: str) -> MicroScan:
    from SurfaceTopography import open_topography
    from SurfaceTopography.Support.UnitConversion import get_unit_conversion_factor

    try:
        reader = open_topography(str(path))
        channel = reader.default_channel
    except Exception as err:  # SurfaceTopography raises many unrelated types on bad files
        raise InputError(path, "file", f"SurfaceTopography cannot read it ({reader_name} expected from the "
                                       f"extension): {type(err).__name__}: {err}") from err
    if channel.dim != 2:
        raise InputError(path, "dimension", f"holds a {channel.dim}-D data set; a 2-D height map is expected")
    if channel.physical_sizes is None:
        raise InputError(path, "physical_sizes", "not stored in the file, so the grid step is unknown")
    if channel.unit is None:
        raise InputError(path, "unit", "not stored in the file, so heights cannot be converted to metres")
    try:
        factor = float(get_unit_conversion_factor(channel.unit, "m"))
    except ValueError as err:
        raise InputError(path, "unit", f"{channel.unit!r} is not a length unit convertible to metres") from err
    try:
        topo = reader.topography()
    except Exception as err:
        raise InputError(path, "heights",
                         f"SurfaceTopography failed to read them: {type(err).__name__}: {err}") from err
    if not topo.is_uniform:
        raise InputError(path, "grid", "is not uniform; a regular height map is expected")
    heights = topo.heights()
    z = np.ma.filled(np.ma.asarray(heights, dtype=np.float64), np.nan) * factor
    dx, dy = (float(p) * factor for p in topo.pixel_size)
    x0, y0 = _x3p_origin(topo.info) if reader.format() == "x3p" else (0.0, 0.0)
    meta = {"format": reader.format(), "unit_in_file": str(channel.unit), "reader": reader_name}
    instrument = topo.info.get("instrument")
    if instrument:
        meta["instrument"] = str(instrument)
    return MicroScan(z, dx, dy, x0, y0, meta)


def _validate(scan: MicroScan, path: Path, expected_step_m, step_tolerance) -> None:
    z = scan.z_m
    if z.ndim != 2 or min(z.shape) < MIN_POINTS_PER_AXIS:
        raise InputError(path, "z_m", f"has shape {z.shape}; at least {MIN_POINTS_PER_AXIS} points per axis "
                                      f"are needed")
    for name in ("dx_m", "dy_m"):
        step = getattr(scan, name)
        if not (math.isfinite(step) and step > 0):
            raise InputError(path, name, f"grid step must be positive, got {step}")
    if np.isinf(z).any():
        raise InputError(path, "z_m", f"holds {int(np.isinf(z).sum())} infinite heights (dropouts must be NaN)")
    if not np.isfinite(z).any():
        raise InputError(path, "z_m", "holds no valid height: every point is NaN (a dropout)")
    if expected_step_m is None:
        return
    expected = (tuple(expected_step_m) if isinstance(expected_step_m, (tuple, list))
                else (expected_step_m, expected_step_m))
    for name, want in zip(("dx_m", "dy_m"), expected):
        step = getattr(scan, name)
        if want is not None and abs(step - want) > step_tolerance * want:
            raise InputError(path, name, f"grid step {step * 1e3:.6g} mm differs from the expected "
                                         f"{want * 1e3:.6g} mm by more than {step_tolerance:.3%}")


def read_scan(path, expected_step_m: float | None = None,
              step_tolerance: float = DEFAULT_STEP_TOLERANCE) -> MicroScan:
    """Read a micro-texture scan and check it.

    Parameters
    ----------
    path : path-like
        A ``roadtex_scan_npz`` file (``.npz``) or any file SurfaceTopography
        reads, recognised by extension (see the module docstring).
    expected_step_m : float or (float, float), optional
        The step the manifest promises, in m: one value for both axes or
        ``(dx, dy)`` (``None`` for an axis skips it); the grid steps must
        match within ``step_tolerance``. ``None`` skips the check.
    step_tolerance : float, optional
        Relative tolerance of that check, default
        :data:`DEFAULT_STEP_TOLERANCE`.

    Returns
    -------
    MicroScan
        Heights and steps in metres.

    Raises
    ------
    roadtex.errors.InputError
        Naming the file and the field: missing or unreadable file, unknown
        extension, malformed archive or metadata, unit not convertible to m,
        non-positive or unexpected step, fewer than
        :data:`MIN_POINTS_PER_AXIS` points per axis, infinite heights, or no
        valid height at all.
    """
    path = Path(path)
    steps = expected_step_m if isinstance(expected_step_m, (tuple, list)) else (expected_step_m,)
    if expected_step_m is not None and not (
            len(steps) in (1, 2) and all(v is None or (_is_real(v) and v > 0) for v in steps)):
        raise ValueError(f"expected_step_m must be a positive number or a (dx, dy) pair, got {expected_step_m!r}")
    if not (_is_real(step_tolerance) and step_tolerance >= 0):
        raise ValueError(f"step_tolerance must be a number >= 0, got {step_tolerance!r}")
    if not path.exists():
        raise InputError(path, "file", "does not exist")
    if not path.is_file():
        raise InputError(path, "file", "is not a regular file")
    if not os.access(path, os.R_OK):
        raise InputError(path, "file", "is not readable (permission denied)")
    ext = path.suffix.lower()
    st_ext = _surface_topography_extensions()
    if ext == NPZ_EXTENSION:
        scan = _read_npz(path)
    elif ext.lstrip(".") in st_ext:
        scan = _read_surface_topography(path, st_ext[ext.lstrip(".")])
    else:
        raise InputError(path, "file name extension",
                         f"{ext or '(none)'} is not a scan format: expected {NPZ_EXTENSION} ({SCAN_FORMAT}) or one "
                         f"SurfaceTopography reads ({', '.join('.' + e for e in sorted(st_ext))})")
    _validate(scan, path, expected_step_m, step_tolerance)
    return scan


# ---------------------------------------------------------------------------
# levelling and holes
# ---------------------------------------------------------------------------


def level(scan: MicroScan) -> tuple[MicroScan, float, float]:
    """Remove the least-squares plane fitted to the valid points.

    Parameters
    ----------
    scan : MicroScan

    Returns
    -------
    levelled : MicroScan
        Heights minus the plane (mean of the valid heights is then 0); NaN
        stay NaN. ``meta["levelling"]`` records the plane.
    slope_x, slope_y : float
        The removed plane's slopes dz/dx and dz/dy (m/m).

    Raises
    ------
    ValueError
        If fewer than three valid points are left.
    """
    z = np.asarray(scan.z_m, dtype=np.float64)
    valid = np.isfinite(z)
    if valid.sum() < 3:
        raise ValueError(f"level: a plane needs at least 3 valid points, the scan has {int(valid.sum())}")
    nx, ny = z.shape
    # Centred coordinates keep the normal equations well conditioned.
    xc = (np.arange(nx) - 0.5 * (nx - 1)) * scan.dx_m
    yc = (np.arange(ny) - 0.5 * (ny - 1)) * scan.dy_m
    X, Y = np.meshgrid(xc, yc, indexing="ij")
    A = np.column_stack([np.ones(valid.sum()), X[valid], Y[valid]])
    (offset, slope_x, slope_y), *_ = np.linalg.lstsq(A, z[valid], rcond=None)
    levelled = z - (offset + slope_x * X + slope_y * Y)
    meta = dict(scan.meta)
    # The offset is the plane's height at the scan's centre.
    meta["levelling"] = {"offset_at_centre_m": float(offset), "slope_x": float(slope_x), "slope_y": float(slope_y)}
    return scan.replace(z_m=levelled, meta=meta), float(slope_x), float(slope_y)


def fill_holes(scan: MicroScan, max_gap_points: int = DEFAULT_MAX_GAP_POINTS) -> tuple[MicroScan, float]:
    """Interpolate short dropout runs, first along x, then along y.

    Runs of at most ``max_gap_points`` NaN are bridged linearly (runs touching
    the scan's edge take the nearest valid value), using the same lane filler
    as :func:`roadtex.surface.psd.profile_psd`. Along x comes first because
    the scanner's lines run along x; the y pass then bridges short runs the x
    pass left. Longer holes stay NaN and are excluded downstream.

    Parameters
    ----------
    scan : MicroScan
    max_gap_points : int, optional
        Longest run bridged, default :data:`DEFAULT_MAX_GAP_POINTS`.

    Returns
    -------
    filled : MicroScan
    filled_fraction : float
        Fraction of all grid points that were filled (also in
        ``meta["holes"]`` with the fraction still missing).
    """
    if not (isinstance(max_gap_points, numbers.Integral) and max_gap_points >= 0):
        raise ValueError(f"max_gap_points must be an integer >= 0, got {max_gap_points!r}")
    z = np.array(scan.z_m, dtype=np.float64)
    n_filled = 0
    for j in range(z.shape[1]):
        if np.isnan(z[:, j]).any():
            z[:, j], k = psd._fill_short_gaps(z[:, j], int(max_gap_points))
            n_filled += k
    for i in range(z.shape[0]):
        if np.isnan(z[i, :]).any():
            z[i, :], k = psd._fill_short_gaps(z[i, :], int(max_gap_points))
            n_filled += k
    fraction = n_filled / z.size
    meta = dict(scan.meta)
    meta["holes"] = {"max_gap_points": int(max_gap_points), "filled_fraction": fraction,
                     "missing_fraction": float(np.isnan(z).mean())}
    return scan.replace(z_m=z, meta=meta), fraction


# ---------------------------------------------------------------------------
# top topography and its spectrum
# ---------------------------------------------------------------------------


def top_topography(z, cut_fraction_of_rms: float = DEFAULT_CUT_FRACTION_OF_RMS) -> tuple[np.ndarray, float]:
    """Top topography: heights below a cutting plane replaced by the plane.

    Deep valleys never touch the rubber (Kanafi and Tuononen 2017), so the
    texture that matters for friction is the part above a cutting plane.

    **The plane.** It is parallel to the mean plane of the valid heights and
    lies ``c = cut_fraction_of_rms`` times their rms (standard deviation about
    the mean) *above* it::

        z_cut = mean(z) + c * rms(z)

    For a Gaussian height distribution the area fraction above it is
    ``1 - Phi(c)`` (0.31 for the default ``c = 0.5``). We read Sun et al.
    2025's "0.5 x RMS" as above the mean because the rubber rests on the
    summits: at tread pressures the real contact is a small fraction of the
    nominal area, and a plane below the mean would keep most valleys, which
    the method means to remove. The papers' exact reference plane is not
    confirmed (the project's friction notes): ``c`` is signed, so ``c = -0.5`` gives the other
    reading (a plane half an rms below the mean). Level the heights first
    (:func:`level`) so the mean plane is horizontal.

    Parameters
    ----------
    z : array_like, shape (nx, ny)
        Heights in m; NaN points are ignored and stay NaN.
    cut_fraction_of_rms : float, optional
        ``c`` above, default :data:`DEFAULT_CUT_FRACTION_OF_RMS` (0.5).

    Returns
    -------
    z_top : ndarray
        ``max(z, z_cut)`` (NaN where ``z`` is NaN).
    area_fraction : float
        Fraction of the valid points strictly above the plane.
    """
    if not (_is_real(cut_fraction_of_rms) and math.isfinite(cut_fraction_of_rms)):
        raise ValueError(f"cut_fraction_of_rms must be a finite number, got {cut_fraction_of_rms!r}")
    z = np.asarray(z, dtype=np.float64)
    valid = np.isfinite(z)
    if not valid.any():
        raise ValueError("top_topography: no valid height (all NaN)")
    v = z[valid]
    mean = v.mean()
    rms = np.sqrt(np.mean((v - mean) ** 2))
    cut = mean + cut_fraction_of_rms * rms
    z_top = np.where(valid & (z < cut), cut, z)
    return z_top, float(np.mean(v > cut))


def _bins_arguments(bins):
    if bins is None:
        return {}
    if isinstance(bins, numbers.Integral) and not isinstance(bins, bool):
        if bins < 1:
            raise ValueError(f"bins must be >= 1, got {bins}")
        return {"nbins": int(bins)}
    return {"q_edges": np.asarray(bins, dtype=np.float64)}


def _top_psd(scan, cut_fraction_of_rms, bins, spacing, window, area_correction, max_missing_fraction):
    if area_correction not in AREA_CORRECTIONS:
        raise ValueError(f"area_correction must be one of {AREA_CORRECTIONS}, got {area_correction!r}")
    levelled, _, _ = level(scan)
    if cut_fraction_of_rms is None:
        z, fraction = levelled.z_m, 1.0
    else:
        z, fraction = top_topography(levelled.z_m, cut_fraction_of_rms)
    # The plane is gone: refitting one to the clipped heights would only tilt the
    # flat floor, so remove just the (raised) mean.
    q, C, info = psd.area_psd_radial(z, scan.dx_m, scan.dy_m, window=window, spacing=spacing, detrend="mean",
                                     max_missing_fraction=max_missing_fraction, **_bins_arguments(bins))
    if area_correction == "divide" and cut_fraction_of_rms is not None:
        if fraction <= 0:
            raise ValueError("top_psd: no point lies above the cutting plane, the area correction is undefined")
        C = C / fraction
    info = dict(info, area_fraction=fraction, cut_fraction_of_rms=cut_fraction_of_rms,
                area_correction=area_correction)
    return q, C, info


def top_psd(scan: MicroScan, cut_fraction_of_rms: float | None = DEFAULT_CUT_FRACTION_OF_RMS, bins=None, *,
            spacing: str = "log", window="hann", area_correction: str = DEFAULT_AREA_CORRECTION,
            max_missing_fraction: float = psd.DEFAULT_MAX_MISSING_FRACTION) -> tuple[np.ndarray, np.ndarray]:
    """Isotropic PSD ``C(q)`` (Persson's convention) of a scan's top topography.

    Steps: :func:`level`, :func:`top_topography` at ``cut_fraction_of_rms``,
    :func:`roadtex.surface.psd.area_psd_radial` (mean removed; holes handled
    as documented there, so fill short dropouts first with
    :func:`fill_holes`), then the area-fraction correction.

    **Area-fraction correction** (``area_correction``), a documented choice
    because the papers' exact factor is not confirmed:

    * ``"divide"`` (default): ``C_top / phi`` with ``phi`` the area fraction
      above the plane. The clipped floor carries no height variance, so the
      variance of the top topography sits on the fraction ``phi`` of the
      area that can touch the rubber; dividing by ``phi`` expresses the
      spectrum per unit of that area instead of per unit nominal area.
    * ``"none"``: ``C_top`` as is; then ``2 pi * integral q C dq`` equals the
      variance of the top topography (Parseval; with a window, the
      window-weighted variance, which on a patch a few roll-off wavelengths
      long scatters by some 10 % about the plain one).

    Parameters
    ----------
    scan : MicroScan
    cut_fraction_of_rms : float or None, optional
        Cutting plane (see :func:`top_topography`), default 0.5; ``None``
        gives the PSD of the whole levelled scan (no cut, no correction).
    bins : int or array_like, optional
        Number of radial bins, or explicit bin edges in rad/m; default as in
        :func:`~roadtex.surface.psd.area_psd_radial` for ``spacing``.
    spacing : {"log", "linear"}, optional
        Radial bin spacing, default ``"log"`` (friction integrals run over
        decades of q).
    window : str or None, optional
        Separable taper, default ``"hann"``; ``None`` for none.
    area_correction : {"divide", "none"}, optional
    max_missing_fraction : float, optional
        Passed to :func:`~roadtex.surface.psd.area_psd_radial`.

    Returns
    -------
    q_radpm : ndarray
        Wavevector magnitude in rad/m.
    C_m4 : ndarray
        PSD in m^4, with ``h_rms^2 = 2 pi * integral q C dq``.
    """
    q, C, _ = _top_psd(scan, cut_fraction_of_rms, bins, spacing, window, area_correction, max_missing_fraction)
    return q, C


def top_psd_table(scan: MicroScan, cut_fraction_of_rms: float | None = DEFAULT_CUT_FRACTION_OF_RMS, bins=None,
                  **kwargs) -> pd.DataFrame:
    """:func:`top_psd` as a table with columns ``q_radpm`` and ``C_m4``.

    ``DataFrame.attrs`` holds ``area_fraction``, ``cut_fraction_of_rms``,
    ``area_correction``, ``dx_m`` and ``dy_m``.
    """
    spacing = kwargs.pop("spacing", "log")
    window = kwargs.pop("window", "hann")
    area_correction = kwargs.pop("area_correction", DEFAULT_AREA_CORRECTION)
    max_missing = kwargs.pop("max_missing_fraction", psd.DEFAULT_MAX_MISSING_FRACTION)
    if kwargs:
        raise TypeError(f"top_psd_table: unknown arguments {sorted(kwargs)}")
    q, C, info = _top_psd(scan, cut_fraction_of_rms, bins, spacing, window, area_correction, max_missing)
    df = pd.DataFrame({"q_radpm": q, "C_m4": C})
    df.attrs.update(area_fraction=info["area_fraction"], cut_fraction_of_rms=cut_fraction_of_rms,
                    area_correction=area_correction, dx_m=scan.dx_m, dy_m=scan.dy_m)
    return df


# ---------------------------------------------------------------------------
# resampling and tread-block windows
# ---------------------------------------------------------------------------


def resample(scan: MicroScan, step_m: float, order: int = 3) -> MicroScan:
    """Interpolate a scan onto a coarser square grid with step ``step_m``.

    The resolution study needs 0.144-0.240 mm from 0.120 mm, which
    SurfaceTopography's integer-factor ``downsample`` cannot give. The new
    grid starts at the same origin and ends at or before the old last node.

    Heights come from an interpolating spline of degree ``order`` (3: cubic,
    1: bilinear; :class:`scipy.interpolate.RectBivariateSpline`) through the
    old nodes, with holes temporarily filled
    (:func:`roadtex.surface.holes.fill_holes`); a new node whose bilinear
    neighbourhood touches an old hole is NaN.

    **Content above the new Nyquist wavenumber** ``pi / step_m`` is not
    filtered out: this mimics an instrument with the same spot sampling at
    the coarser step, as in the thesis's resolution study. Waves between the
    new and the old Nyquist wavenumbers fold back (alias) below the new
    Nyquist, slightly damped by the spline's own low-pass; read a PSD of the
    result with that in mind near ``pi / step_m``.

    Parameters
    ----------
    scan : MicroScan
    step_m : float
        New step along both axes in m.
    order : int, optional
        Spline degree, 1 to 5 (the scan needs more than ``order`` points per
        axis); default 3.

    Returns
    -------
    MicroScan
        With ``meta["resampled_from_m"] = (dx_m, dy_m)`` of the input.
    """
    if not (_is_real(step_m) and step_m > 0):
        raise ValueError(f"step_m must be a positive number, got {step_m!r}")
    if order not in (1, 2, 3, 4, 5):
        raise ValueError(f"order must be an integer from 1 to 5, got {order!r}")
    z = np.asarray(scan.z_m, dtype=np.float64)
    nx, ny = z.shape
    nx_new = int(math.floor((nx - 1) * scan.dx_m / step_m + _COUNT_SLACK)) + 1
    ny_new = int(math.floor((ny - 1) * scan.dy_m / step_m + _COUNT_SLACK)) + 1
    ix = np.minimum(np.arange(nx_new) * step_m / scan.dx_m, nx - 1)
    iy = np.minimum(np.arange(ny_new) * step_m / scan.dy_m, ny - 1)
    hole = np.isnan(z)
    filled = holes.fill_holes(z)[0] if hole.any() else z
    # An interpolating spline with FITPACK's end conditions: unlike ndimage's prefiltered
    # splines it needs no mirror or constant extension, which would bend a sloped
    # surface near the edges. Index coordinates keep the knots well conditioned.
    from scipy import (  # on first use: every estimate job imports this module
        interpolate,
        ndimage,
    )

    spline = interpolate.RectBivariateSpline(np.arange(nx), np.arange(ny), filled, kx=order, ky=order, s=0)
    z_new = spline(ix, iy)
    if hole.any():
        coords = np.meshgrid(ix, iy, indexing="ij")
        touched = ndimage.map_coordinates(hole.astype(np.float64), coords, order=1, mode="nearest") > 0
        z_new[touched] = np.nan
    meta = dict(scan.meta)
    meta["resampled_from_m"] = [scan.dx_m, scan.dy_m]
    meta["resample_order"] = int(order)
    return scan.replace(z_m=z_new, dx_m=float(step_m), dy_m=float(step_m), meta=meta)


def windows_along(scan: MicroScan, window_length_m: float, window_width_m: float, step_m: float = DRAG_STEP_M,
                  y_centre_m: float | None = None):
    """Sub-scans under a tread block dragged along x, one every ``step_m``.

    The block (``window_length_m`` along x by ``window_width_m`` along y) is
    snapped to whole grid points. The first window starts at the scan's first
    row; the window centres then advance by ``step_m`` (each snapped to the
    nearest grid row) while the window lies inside the scan.

    Parameters
    ----------
    scan : MicroScan
    window_length_m, window_width_m : float
        Tread-block footprint in m.
    step_m : float, optional
        Advance along x, default :data:`DRAG_STEP_M` (1 mm).
    y_centre_m : float, optional
        Lateral centre of the block, default the scan's centre line.

    Yields
    ------
    x_centre_m : float
        Centre of the snapped window along x (within ``dx_m / 2`` of the
        nominal 1 mm grid).
    window : MicroScan
        The heights under the block.
    """
    if not (_is_real(step_m) and step_m > 0):
        raise ValueError(f"step_m must be a positive number, got {step_m!r}")
    nx, ny = scan.shape
    nwx = int(round(window_length_m / scan.dx_m))
    nwy = int(round(window_width_m / scan.dy_m))
    if not (1 <= nwx <= nx and 1 <= nwy <= ny):
        raise ValueError(f"a {window_length_m} m x {window_width_m} m window ({nwx} x {nwy} points) does not fit "
                         f"in the {nx} x {ny} scan")
    if y_centre_m is None:
        j0 = (ny - nwy) // 2
    else:
        j0 = int(round((y_centre_m - scan.y0_m) / scan.dy_m - 0.5 * (nwy - 1)))
        if not 0 <= j0 <= ny - nwy:
            raise ValueError(f"a window {window_width_m} m wide centred at y = {y_centre_m} m leaves the scan")
    half = 0.5 * (nwx - 1) * scan.dx_m
    first = scan.x0_m + half
    k = 0
    while True:
        i0 = int(round((first + k * step_m - half - scan.x0_m) / scan.dx_m))
        if i0 + nwx > nx:
            return
        window = scan.replace(z_m=scan.z_m[i0:i0 + nwx, j0:j0 + nwy], x0_m=scan.x0_m + i0 * scan.dx_m,
                              y0_m=scan.y0_m + j0 * scan.dy_m)
        yield window.x0_m + half, window
        k += 1


def write_scan(path, scan: MicroScan, processing: dict | None = None) -> Path:
    """Write a (processed) scan as ``roadtex_scan_npz``, atomically; :func:`read_scan` reads it back.

    The scan's own metadata is kept (the instrument's record) and
    ``processing`` is stored under ``metadata_json["processing"]``, appended
    to any earlier processing steps.
    """
    from roadtex.atomic import write_atomic

    if not isinstance(scan, MicroScan):
        raise TypeError(f"scan must be a MicroScan, got {type(scan).__name__}")
    meta = {k: v for k, v in dict(scan.meta).items() if k not in ("format", "format_version")}
    steps = list(meta.pop("processing", []) or [])
    if processing:
        steps.append(processing)
    meta.update(format=SCAN_FORMAT, format_version=SCAN_FORMAT_VERSION, processing=steps)
    arrays = {"z_m": np.asarray(scan.z_m, dtype=np.float64), "dx_m": np.float64(scan.dx_m),
              "dy_m": np.float64(scan.dy_m), "x0_m": np.float64(scan.x0_m), "y0_m": np.float64(scan.y0_m),
              "metadata_json": np.array(json.dumps(meta, sort_keys=True, default=float))}
    return write_atomic(Path(path), lambda fh: np.savez(fh, **arrays))
