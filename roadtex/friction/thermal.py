"""Thermal camera processing: raw Lepton frames, count-to-temperature calibration, block temperatures.

The thesis calibrated a FLIR Lepton against a FLIR ThermaCAM on a glass of
cooling water and found a quadratic relation between pixel value and
temperature. Such a fit is valid only for *raw* counts: in AGC mode the grey
levels come from a histogram mapping recomputed every frame (and many tools
rescale each frame to its own minimum and maximum), so the same temperature
gives different grey levels in different frames. Everything here works on raw
14-bit counts, which are a fixed (per camera, per session) function of the
scene's radiance. The quadratic is an approximation over the calibrated count
range: :class:`CalibrationFit` warns and flags evaluations outside it.

Frame format (``lepton_png``)
-----------------------------
One frame per file: a single-channel 16-bit PNG, 80 pixels wide and 60 high
(Lepton 2.x), each pixel a raw 14-bit count (0..16383) captured with AGC and
radiometric TLinear output off. ``.npy`` files holding a ``uint16`` array of
shape (60, 80) are read as well.
"""

from __future__ import annotations

import dataclasses
import math
import warnings
from pathlib import Path

import cv2
import numpy as np

from roadtex.errors import InputError

# FLIR Lepton 2.x datasheet: 80 x 60 active pixels, 14-bit raw video.
FRAME_SHAPE = (60, 80)  # rows, columns
COUNT_BITS = 14
MAX_COUNT = 2 ** COUNT_BITS - 1
# A quadratic has 3 coefficients; one more point is the least that leaves a residual.
MIN_CALIBRATION_POINTS = 4
FRAME_SUFFIXES = (".png", ".npy")


class CalibrationExtrapolationWarning(UserWarning):
    """Counts outside the range the quadratic calibration was fitted on."""


@dataclasses.dataclass(frozen=True)
class CalibrationFit:
    """``T = a + b n + c n^2`` from raw counts ``n`` to temperature in C.

    Attributes
    ----------
    a_C, b_C_per_count, c_C_per_count2 : float
        Coefficients (the thesis's quadratic).
    count_min, count_max : float
        Range of the calibration counts; outside it the fit extrapolates.
    residuals_C : tuple of float
        Fitted minus reference temperature at each calibration point.
    rms_C : float
        Root mean square of the residuals.
    """

    a_C: float
    b_C_per_count: float
    c_C_per_count2: float
    count_min: float
    count_max: float
    residuals_C: tuple
    rms_C: float

    def extrapolated(self, counts) -> bool:
        """True if any of ``counts`` lies outside the calibrated range."""
        n = np.asarray(counts, dtype=np.float64)
        return bool(np.any(n < self.count_min) or np.any(n > self.count_max))

    def temperature_C(self, counts):
        """Temperature in C of raw counts; warns (:class:`CalibrationExtrapolationWarning`) outside the range."""
        n = np.asarray(counts, dtype=np.float64)
        if self.extrapolated(n):
            warnings.warn(f"counts {n.min():.0f}..{n.max():.0f} extend outside the calibrated range "
                          f"{self.count_min:.0f}..{self.count_max:.0f}: the quadratic is extrapolated",
                          CalibrationExtrapolationWarning, stacklevel=2)
        T = self.a_C + n * (self.b_C_per_count + n * self.c_C_per_count2)
        return float(T) if T.ndim == 0 else T

    def to_dict(self) -> dict:
        """JSON-ready mapping (inverse of :meth:`from_dict`)."""
        d = dataclasses.asdict(self)
        d["residuals_C"] = list(self.residuals_C)
        return d

    @classmethod
    def from_dict(cls, data: dict, source="<calibration>") -> CalibrationFit:
        """From :meth:`to_dict` output.

        Raises
        ------
        InputError
            Naming ``source`` and the missing, unknown or malformed field.
        """
        if not isinstance(data, dict):
            raise InputError(source, "calibration", f"must be a mapping, got {type(data).__name__}")
        fields = [f.name for f in dataclasses.fields(cls)]
        for key in data:
            if key not in fields:
                raise InputError(source, key, f"unknown field; expected {fields}")
        values = {}
        for key in fields:
            if key not in data:
                raise InputError(source, key, "missing")
            if key == "residuals_C":
                try:
                    values[key] = tuple(float(v) for v in data[key])
                except (TypeError, ValueError) as exc:
                    raise InputError(source, key, "must be a list of numbers") from exc
                continue
            v = data[key]
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
                raise InputError(source, key, f"must be a finite number, got {v!r}")
            values[key] = float(v)
        if values["count_min"] > values["count_max"]:
            raise InputError(source, "count_min", "exceeds count_max")
        return cls(**values)


def _check_counts(n, what):
    if not np.all(np.isfinite(n)):
        raise ValueError(f"{what} must be finite")
    if np.any(n < 0) or np.any(n > MAX_COUNT):
        raise ValueError(f"{what} must be raw {COUNT_BITS}-bit counts in 0..{MAX_COUNT}, got "
                         f"{n.min():g}..{n.max():g} (AGC or TLinear output cannot be calibrated this way)")


def fit_calibration(raw_counts, reference_T_C) -> CalibrationFit:
    """Least-squares quadratic ``T = a + b n + c n^2`` through calibration pairs.

    Parameters
    ----------
    raw_counts : array_like
        Raw counts of the calibration target (e.g. averaged over the glass).
    reference_T_C : array_like
        The reference camera's temperature of the same target, in C.

    Raises
    ------
    ValueError
        Fewer than :data:`MIN_CALIBRATION_POINTS` pairs, unequal lengths,
        counts outside 0..16383 or fewer than 3 distinct counts.
    """
    n = np.asarray(raw_counts, dtype=np.float64).ravel()
    T = np.asarray(reference_T_C, dtype=np.float64).ravel()
    if n.size != T.size:
        raise ValueError(f"raw_counts ({n.size}) and reference_T_C ({T.size}) differ in length")
    if n.size < MIN_CALIBRATION_POINTS:
        raise ValueError(f"a quadratic calibration needs at least {MIN_CALIBRATION_POINTS} points, got {n.size}")
    _check_counts(n, "raw_counts")
    if not np.all(np.isfinite(T)):
        raise ValueError("reference_T_C must be finite")
    if np.unique(n).size < 3:
        raise ValueError("raw_counts need at least 3 distinct values for a quadratic")
    # Centred and scaled counts keep the normal equations well conditioned (n^2 ~ 1e8).
    centre, scale = n.mean(), max(np.ptp(n), 1.0)
    u = (n - centre) / scale
    p2, p1, p0 = np.polyfit(u, T, 2)
    c = p2 / scale ** 2
    b = p1 / scale - 2.0 * c * centre
    a = p0 - p1 * centre / scale + p2 * (centre / scale) ** 2
    residuals = (p0 + u * (p1 + u * p2)) - T
    return CalibrationFit(float(a), float(b), float(c), float(n.min()), float(n.max()),
                          tuple(float(r) for r in residuals), float(np.sqrt(np.mean(residuals ** 2))))


def _mask_for(frame, mask):
    m = np.asarray(mask)
    if m.shape != np.shape(frame):
        raise ValueError(f"mask shape {m.shape} differs from the frame's {np.shape(frame)}")
    m = m.astype(bool)
    if not m.any():
        raise ValueError("mask selects no pixel")
    return m


def mean_temperature(frame_counts, mask, fit: CalibrationFit) -> float:
    """Mean temperature in C over the masked pixels (the block's area).

    Each pixel is converted before averaging, as the thesis averaged
    temperatures: the quadratic does not commute with the mean.
    """
    frame = np.asarray(frame_counts, dtype=np.float64)
    m = _mask_for(frame, mask)
    _check_counts(frame[m], "frame_counts")
    return float(np.mean(fit.temperature_C(frame[m])))


def temperature_rise(before_counts, after_counts, mask, fit: CalibrationFit) -> float:
    """Mean temperature after minus before over the mask, in K."""
    return mean_temperature(after_counts, mask, fit) - mean_temperature(before_counts, mask, fit)


def read_lepton_frame(path) -> np.ndarray:
    """Read one raw Lepton frame (``lepton_png`` or ``.npy``, see the module doc).

    Returns
    -------
    numpy.ndarray
        ``uint16`` array of shape (60, 80).

    Raises
    ------
    InputError
        Missing or unreadable file, wrong suffix, not 16-bit single-channel,
        wrong size, or counts above 16383.
    """
    path = Path(path)
    if not path.is_file():
        raise InputError(path, "file", "does not exist")
    suffix = path.suffix.lower()
    if suffix not in FRAME_SUFFIXES:
        raise InputError(path, "file", f"suffix {path.suffix!r} is not one of {list(FRAME_SUFFIXES)}")
    if suffix == ".png":
        image = cv2.imread(str(path), cv2.IMREAD_UNCHANGED)
        if image is None:
            raise InputError(path, "file", "cannot be read as a PNG image")
    else:
        try:
            image = np.load(path, allow_pickle=False)
        except Exception as exc:  # numpy raises ValueError/OSError/EOFError for bad files
            raise InputError(path, "file", f"cannot be read as NPY ({exc})") from exc
    if image.dtype != np.uint16:
        raise InputError(path, "dtype", f"must be 16-bit unsigned raw counts, got {image.dtype}"
                         " (an 8-bit image is AGC output and cannot be calibrated)")
    if image.shape != FRAME_SHAPE:
        raise InputError(path, "size", f"must be {FRAME_SHAPE[1]} x {FRAME_SHAPE[0]} pixels (width x height) "
                         f"single-channel, got shape {image.shape}")
    if int(image.max()) > MAX_COUNT:
        raise InputError(path, "counts", f"values up to {int(image.max())} exceed the {COUNT_BITS}-bit "
                         f"maximum {MAX_COUNT}")
    return image


# ---------------------------------------------------------------------------
# regions and the calibration series (format thermal_calibration_csv)
# ---------------------------------------------------------------------------

#: Columns of a ``thermal_calibration_csv`` file, in order.
CALIBRATION_COLUMNS = ("frame", "time_s", "reference_T_C")


def disk_mask(region_px: dict, shape=FRAME_SHAPE) -> np.ndarray:
    """Pixels whose centres lie within ``radius`` of ``(centre_row, centre_col)``."""
    try:
        r0, c0, radius = (float(region_px[k]) for k in ("centre_row", "centre_col", "radius"))
    except (KeyError, TypeError, ValueError) as err:
        raise ValueError(f"a disk region needs numeric centre_row, centre_col and radius, got {region_px!r}") from err
    rows, cols = np.indices(shape)
    mask = (rows - r0) ** 2 + (cols - c0) ** 2 <= radius ** 2
    if not mask.any():
        raise ValueError(f"disk region {region_px!r} selects no pixel of a {shape[1]} x {shape[0]} frame")
    return mask


def rectangle_mask(region_px: dict, shape=FRAME_SHAPE) -> np.ndarray:
    """Pixels ``[row0, row0 + rows) x [col0, col0 + cols)``, which must lie inside the frame."""
    try:
        r0, c0, nr, nc = (region_px[k] for k in ("row0", "col0", "rows", "cols"))
    except (KeyError, TypeError) as err:
        raise ValueError(f"a rectangle region needs row0, col0, rows and cols, got {region_px!r}") from err
    if not all(isinstance(v, int) and not isinstance(v, bool) for v in (r0, c0, nr, nc)):
        raise ValueError(f"rectangle region values must be integers, got {region_px!r}")
    if r0 < 0 or c0 < 0 or nr < 1 or nc < 1 or r0 + nr > shape[0] or c0 + nc > shape[1]:
        raise ValueError(f"rectangle region {region_px!r} does not lie inside a {shape[1]} x {shape[0]} frame")
    mask = np.zeros(shape, dtype=bool)
    mask[r0:r0 + nr, c0:c0 + nc] = True
    return mask


def read_calibration_series(path, region_px: dict):
    """The calibration pairs of a cooling-target series: mean raw counts and reference temperature.

    Parameters
    ----------
    path : path-like
        ``thermal_calibration_csv``: columns :data:`CALIBRATION_COLUMNS`;
        ``frame`` is a raw frame's path relative to the CSV's folder.
    region_px : dict
        The averaged disk (``centre_row``, ``centre_col``, ``radius``).

    Returns
    -------
    pandas.DataFrame
        ``frame``, ``time_s``, ``reference_T_C``, ``counts_mean`` (mean raw
        count over the region), in file order.

    Raises
    ------
    InputError
        Naming the file (the CSV or a frame) and the field: missing columns,
        non-numeric or non-finite values, time not increasing, fewer than
        :data:`MIN_CALIBRATION_POINTS` rows, a frame that cannot be read.
    """
    import pandas as pd

    path = Path(path)
    try:
        df = pd.read_csv(path)
    except FileNotFoundError as err:
        raise InputError(path, "file", "does not exist") from err
    except (pd.errors.ParserError, pd.errors.EmptyDataError, UnicodeDecodeError) as err:
        raise InputError(path, "file", f"is not a readable CSV file ({err})") from err
    missing = [c for c in CALIBRATION_COLUMNS if c not in df.columns]
    if missing:
        raise InputError(path, missing[0], f"missing column; expected {list(CALIBRATION_COLUMNS)}, "
                                           f"found {list(df.columns)}")
    if len(df) < MIN_CALIBRATION_POINTS:
        raise InputError(path, "rows", f"{len(df)} calibration images; a quadratic fit with a residual needs at "
                                       f"least {MIN_CALIBRATION_POINTS}")
    for col in ("time_s", "reference_T_C"):
        values = pd.to_numeric(df[col], errors="coerce")
        bad = np.flatnonzero(~np.isfinite(values.to_numpy(dtype=float)))
        if bad.size:
            raise InputError(path, col, f"row {int(bad[0]) + 2}: {df[col].iloc[bad[0]]!r} is not a finite number")
        df[col] = values.astype(float)
    if np.any(np.diff(df["time_s"].to_numpy()) <= 0):
        i = int(np.flatnonzero(np.diff(df["time_s"].to_numpy()) <= 0)[0])
        raise InputError(path, "time_s", f"row {i + 3}: time must increase (the series is one cooling run)")
    try:
        mask = disk_mask(region_px)
    except ValueError as err:
        raise InputError(path, "region_px", str(err)) from err
    counts = []
    for name in df["frame"].astype(str):
        frame = read_lepton_frame(path.parent / name)
        counts.append(float(frame[mask].mean()))
    out = df[list(CALIBRATION_COLUMNS)].copy()
    out["frame"] = out["frame"].astype(str)
    out["counts_mean"] = counts
    return out
