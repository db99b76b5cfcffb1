"""Tread-block drag tests on the six-component force table: reading and processing the logs.

The thesis (section 3.2) drags a tread block, pressed a vertical displacement
of 1-3 mm onto the flat concrete block or the Belgian paving, with the CNC at
1-12 m/min over the force table, and takes ``mu = Fx / Fz`` (its Eq. 24): near
zero at the start, a steep static-friction rise, then a level with
stick-slip oscillation that is large at 1 mm and shrinks at 2 and 3 mm. Its
trend line is the average over the speeds at each position. This module is
the processing side; it never imports the virtual site (:mod:`roadtex.site`).

File format ``force_table_csv``
-------------------------------
A CSV file with one header row and the columns, in this order (extra columns
are kept by the reader):

========  =====================================================  ===========
column    meaning                                                written as
========  =====================================================  ===========
time_s    time since the log started, s; uniform at the rate     ``%.6f``
x_m       CNC position along the drag line, section frame, m     ``%.7f``
fx_N      force along the drag direction on the table, N         ``%.4f``
fy_N      lateral force, N                                       ``%.4f``
fz_N      normal force, N, positive when the block presses       ``%.4f``
mx_N_m    moment about the table's x axis, N m                   ``%.5f``
my_N_m    moment about the table's y axis, N m                   ``%.5f``
mz_N_m    moment about the table's z axis, N m                   ``%.5f``
========  =====================================================  ===========

The precisions (1 us, 0.1 um, 0.1 mN, 0.01 mN m) lie far below the CNC's
position read-out and the load cells' noise, so rounding never shows in
``mu``. Writers: :func:`roadtex.site.instruments.force_table.write_force_log`.

Centre of pressure
------------------
The moments are about the table's measuring origin, which lies ``depth`` below
the contact surface; with the origin and the table's yaw from the drag line
(manifest ``table_origin``, :class:`TableOrigin`), the forces and moments give
where the normal load acts (:func:`centre_of_pressure`): its offset from the
block centre along the drag tells a block resting on one edge (a tilt) from
one resting on its whole face, which the friction alone barely does.

Processing
----------
:func:`experimental_mu` is ``Fx / Fz`` where ``Fz`` exceeds a threshold;
:func:`sliding_window` finds steady sliding after the static peak (criterion
in its docstring); :func:`mu_on_positions` averages ``mu`` in 1 mm bins of
CNC position; :func:`trend_line` averages such curves over the speeds.
"""

from __future__ import annotations

import dataclasses
import math
import numbers
from pathlib import Path

import numpy as np
import pandas as pd

from roadtex.errors import InputError
from roadtex.friction.scan import DRAG_STEP_M

__all__ = [
    "COLUMN_FORMATS", "DEFAULT_MIN_FZ_N", "DEFAULT_MIN_SAMPLES", "FORMAT", "LOG_COLUMNS", "MAX_GAP_PERIODS",
    "POSITION_BIN_M", "RATE_TOLERANCE", "SlidingWindow", "TableOrigin", "centre_of_pressure", "cnc_speed_m_s",
    "experimental_mu", "mu_on_positions", "read_force_log", "sliding_window", "trend_line",
]

#: Name of the log format.
FORMAT = "force_table_csv"
#: Columns of a force-table log, in file order.
LOG_COLUMNS = ("time_s", "x_m", "fx_N", "fy_N", "fz_N", "mx_N_m", "my_N_m", "mz_N_m")
#: printf formats of the columns (see the module docstring for the resulting precisions).
COLUMN_FORMATS = {"time_s": "%.6f", "x_m": "%.7f", "fx_N": "%.4f", "fy_N": "%.4f", "fz_N": "%.4f",
                  "mx_N_m": "%.5f", "my_N_m": "%.5f", "mz_N_m": "%.5f"}

#: A time step longer than this many sample periods is a gap (dropped samples): a
#: uniform log jitters by far less, and one lost sample already doubles the step.
MAX_GAP_PERIODS = 1.5
#: Relative tolerance of the log's median sample interval against the expected rate:
#: a DAQ clock is good to well under 0.1 %, and time stamps are written to 1 us.
RATE_TOLERANCE = 0.01
#: Fewest samples of a usable log: the static peak, the release and a steady part
#: each need a few tens of samples (a 12 m/min run at 500 Hz still has ~500).
DEFAULT_MIN_SAMPLES = 50
#: Normal force below which ``mu`` is undefined (NaN), N: about ten times the load
#: cells' noise (~1.5 N) and under a tenth of the lightest load of the tests (the
#: block pressed 1 mm, ~100 N), so only an unloaded or lifted block is excluded.
DEFAULT_MIN_FZ_N = 15.0
#: Width of the position bins of :func:`mu_on_positions`: the estimator's 1 mm step.
POSITION_BIN_M = DRAG_STEP_M

# sliding_window defaults (see its docstring).
#: CNC speed is differentiated over this time either side of a sample: the 1 um
#: position read-out would make a one-sample difference at 1 m/min and 1 kHz 6 % noisy.
SPEED_SMOOTHING_S = 0.01
#: A sample is at cruise speed within this fraction of the run's cruise speed.
SPEED_TOLERANCE = 0.02
#: The static peak is sought within this fraction of the CNC's travel from its start.
PEAK_SEARCH_FRACTION = 0.1
#: mu is smoothed over this much CNC travel to find the release from the peak: several
#: stick-slip events long (they are 0.1-1 mm apart), short against the 170-220 mm drag.
RELEASE_SMOOTHING_M = 2e-3
#: The release is where the smoothed mu first falls within this fraction of the
#: steady median.
RELEASE_TOLERANCE = 0.05
#: Steady sliding starts this long after the release: the break-away rings the table
#: (a lightly damped resonance of order 100 Hz), which dies out within ~0.1 s.
SETTLE_S = 0.1


def _is_number(v) -> bool:
    return isinstance(v, numbers.Real) and not isinstance(v, bool) and math.isfinite(v)


def _row_text(i: int) -> str:
    # Data row i (0-based) sits on file line i + 2, under the header.
    return f"data row {i + 1} (line {i + 2})"


def read_force_log(path, sample_rate_Hz: float | None = None, min_samples: int = DEFAULT_MIN_SAMPLES) -> pd.DataFrame:
    """Read and validate a force-table log (format ``force_table_csv``).

    Parameters
    ----------
    path : path-like
    sample_rate_Hz : float, optional
        The rate the manifest promises; the log's median sample interval must
        match it within :data:`RATE_TOLERANCE`. ``None`` takes the log's own.
    min_samples : int, optional
        Fewest rows accepted, default :data:`DEFAULT_MIN_SAMPLES`.

    Returns
    -------
    pandas.DataFrame
        The columns of :data:`LOG_COLUMNS` as float64 (extra columns kept as
        read); ``attrs`` holds ``path`` and ``sample_rate_Hz``.

    Raises
    ------
    InputError
        Naming the file and the field: a missing or unreadable file; the
        first missing column; a non-numeric or non-finite value (column and
        row); time stamps that do not increase (row); a gap of more than
        :data:`MAX_GAP_PERIODS` sample periods (the time it starts); a rate
        that differs from ``sample_rate_Hz``; fewer than ``min_samples`` rows.
    ValueError
        For a bad ``sample_rate_Hz`` or ``min_samples`` argument.
    """
    if sample_rate_Hz is not None and not (_is_number(sample_rate_Hz) and sample_rate_Hz > 0):
        raise ValueError(f"sample_rate_Hz must be a positive number or None, got {sample_rate_Hz!r}")
    if not (isinstance(min_samples, numbers.Integral) and min_samples >= 2):
        raise ValueError(f"min_samples must be an integer >= 2, got {min_samples!r}")
    path = Path(path)
    if not path.is_file():
        raise InputError(path, "file", "does not exist")
    try:
        # Strings first, so a bad cell can be reported with its row as written.
        raw = pd.read_csv(path, dtype=str, keep_default_na=False)
    except pd.errors.EmptyDataError as exc:
        raise InputError(path, "file", f"is empty; expected a header row with {list(LOG_COLUMNS)}") from exc
    except Exception as exc:  # pandas raises several types for malformed CSV
        raise InputError(path, "file", f"cannot be read as CSV ({exc})") from exc
    raw.columns = [str(c).strip() for c in raw.columns]
    missing = [c for c in LOG_COLUMNS if c not in raw.columns]
    if missing:
        raise InputError(path, missing[0], f"column missing; expected columns {list(LOG_COLUMNS)}, "
                                           f"found {list(raw.columns)}")
    df = raw.copy()
    for column in LOG_COLUMNS:
        text = raw[column].str.strip()
        values = pd.to_numeric(text, errors="coerce").to_numpy(dtype=np.float64)
        bad = ~np.isfinite(values)
        if bad.any():
            i = int(np.argmax(bad))
            raise InputError(path, column, f"{_row_text(i)}: {raw[column].iloc[i]!r} is not a finite number")
        df[column] = values
    n = len(df)
    if n < min_samples:
        raise InputError(path, "rows", f"{n} samples; a drag log needs at least {min_samples}")
    t = df["time_s"].to_numpy()
    dt = np.diff(t)
    if np.any(dt <= 0):
        i = int(np.argmax(dt <= 0)) + 1
        raise InputError(path, "time_s", f"does not increase at {_row_text(i)}: {t[i]} s after {t[i - 1]} s")
    period = float(np.median(dt))
    if sample_rate_Hz is not None:
        expected = 1.0 / sample_rate_Hz
        if abs(period - expected) > RATE_TOLERANCE * expected:
            raise InputError(path, "time_s", f"median sample interval {period:.6g} s ({1.0 / period:.6g} Hz) does "
                                             f"not match the expected rate of {sample_rate_Hz:.6g} Hz")
        period = expected
    gap = dt > MAX_GAP_PERIODS * period
    if gap.any():
        i = int(np.argmax(gap))
        raise InputError(path, "time_s", f"gap of {dt[i]:.6g} s ({dt[i] / period:.1f} sample periods) after "
                                         f"t = {t[i]:.6f} s ({_row_text(i)}); samples were lost")
    df.attrs.update(path=str(path), sample_rate_Hz=1.0 / period)
    return df


def _column(df: pd.DataFrame, name: str) -> np.ndarray:
    if name not in df.columns:
        raise ValueError(f"the log has no column {name!r}")
    return df[name].to_numpy(dtype=np.float64)


def experimental_mu(df: pd.DataFrame, min_fz_N: float = DEFAULT_MIN_FZ_N) -> np.ndarray:
    """Friction coefficient ``Fx / Fz`` (thesis Eq. 24) per sample.

    Parameters
    ----------
    df : pandas.DataFrame
        A log (:func:`read_force_log`) with ``fx_N`` and ``fz_N``.
    min_fz_N : float, optional
        ``mu`` is NaN where ``fz_N <= min_fz_N`` (default
        :data:`DEFAULT_MIN_FZ_N`): the block is not loaded there.

    Returns
    -------
    numpy.ndarray
    """
    if not (_is_number(min_fz_N) and min_fz_N >= 0):
        raise ValueError(f"min_fz_N must be a number >= 0, got {min_fz_N!r}")
    fx, fz = _column(df, "fx_N"), _column(df, "fz_N")
    loaded = fz > min_fz_N
    return np.where(loaded, fx / np.where(loaded, fz, 1.0), np.nan)


@dataclasses.dataclass(frozen=True)
class SlidingWindow:
    """Where a drag log slides steadily.

    Attributes
    ----------
    start, stop : int
        Sample range ``[start, stop)`` of steady sliding.
    peak_index : int
        Sample of the static peak.
    peak_mu : float
        ``mu`` at the peak.
    steady_mu : float
        Median ``mu`` at cruise speed after the peak.
    release_index : int
        First sample after the peak where the smoothed ``mu`` is back at the
        steady level.
    speed_m_s : float
        The CNC's cruise speed.
    """

    start: int
    stop: int
    peak_index: int
    peak_mu: float
    steady_mu: float
    release_index: int
    speed_m_s: float

    @property
    def mask_slice(self) -> slice:
        return slice(self.start, self.stop)

    def mask(self, n: int) -> np.ndarray:
        """Boolean mask of length ``n``, True in the window."""
        m = np.zeros(n, dtype=bool)
        m[self.start:self.stop] = True
        return m


def _moving_nanmean(values: np.ndarray, n: int) -> np.ndarray:
    """Centred moving mean over ``n`` samples ignoring NaN (NaN where a window has none)."""
    n = max(1, int(n))
    finite = np.isfinite(values)
    cs = np.concatenate([[0.0], np.cumsum(np.where(finite, values, 0.0))])
    cn = np.concatenate([[0], np.cumsum(finite)])
    half = n // 2
    idx = np.arange(values.size)
    lo = np.clip(idx - half, 0, values.size)
    hi = np.clip(idx - half + n, 0, values.size)
    count = cn[hi] - cn[lo]
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.where(count > 0, (cs[hi] - cs[lo]) / np.maximum(count, 1), np.nan)


def cnc_speed_m_s(df: pd.DataFrame, smoothing_s: float = SPEED_SMOOTHING_S) -> np.ndarray:
    """CNC speed from ``x_m``: a central difference over ``+-smoothing_s``."""
    t, x = _column(df, "time_s"), _column(df, "x_m")
    if t.size < 2:
        raise ValueError("a speed needs at least two samples")
    period = float(np.median(np.diff(t)))
    h = max(1, int(round(smoothing_s / period)))
    i = np.arange(t.size)
    lo, hi = np.clip(i - h, 0, t.size - 1), np.clip(i + h, 0, t.size - 1)
    return (x[hi] - x[lo]) / (t[hi] - t[lo])


@dataclasses.dataclass(frozen=True)
class TableOrigin:
    """The force table's measuring origin: where its moments are taken about.

    Attributes
    ----------
    x_m, y_m : float
        The origin in the section's frame (the scan's and the drag line's).
    depth_m : float
        How far the origin lies below the contact surface (a plate's origin sits
        under its top by the plate's and the sample's thickness).
    yaw_deg : float
        Angle of the table's x axis from the drag line (the table's channels are
        turned back by it before the centre of pressure is taken).
    """

    x_m: float
    y_m: float
    depth_m: float
    yaw_deg: float = 0.0

    def __post_init__(self):
        for name in ("x_m", "y_m", "depth_m", "yaw_deg"):
            if not _is_number(getattr(self, name)):
                raise ValueError(f"table_origin.{name} must be a finite number, got {getattr(self, name)!r}")
        if self.depth_m < 0:
            raise ValueError(f"table_origin depth must be >= 0 (the origin under the surface), got {self.depth_m!r}")
        if abs(self.yaw_deg) >= 45:
            raise ValueError(f"table_origin.yaw_deg {self.yaw_deg!r} is no misalignment (|yaw| < 45 deg expected)")

    @classmethod
    def from_metadata(cls, md, path) -> TableOrigin:
        """From a drag run's manifest ``table_origin`` (``x_m``, ``y_m``, ``depth_mm``, ``yaw_deg``)."""
        try:
            return cls(float(md["x_m"]), float(md["y_m"]), float(md["depth_mm"]) * 1e-3, float(md.get("yaw_deg", 0.0)))
        except (KeyError, TypeError, ValueError) as err:
            raise InputError(path, "metadata.table_origin",
                             f"x_m, y_m and depth_mm as numbers, depth_mm >= 0, yaw_deg optional ({err})") from err


def centre_of_pressure(df: pd.DataFrame, origin: TableOrigin, min_fz_N: float = DEFAULT_MIN_FZ_N
                       ) -> tuple[np.ndarray, np.ndarray]:
    """Where the normal load acts, sample by sample, in the section's frame (m).

    The table measures the forces ``(Fx, Fy, -Fz)`` (z up; ``fz_N`` is the block's push, positive)
    and their moments about the origin, which lies ``depth`` below the contact. With the force
    applied at ``r = (rx, ry, depth)`` from the origin, ``My = depth Fx + rx Fz`` and
    ``Mx = -ry Fz - depth Fy``, so ``rx = (My - depth Fx) / Fz`` and ``ry = -(Mx + depth Fy) / Fz``
    (the channels first turned from the table's axes into the drag line's by ``yaw_deg``).
    NaN where ``fz_N`` is under ``min_fz_N`` (an unloaded block has no centre of pressure).

    Returns
    -------
    x_cp_m, y_cp_m : ndarray
    """
    fxm, fym, fz, mxm, mym = (_column(df, name) for name in ("fx_N", "fy_N", "fz_N", "mx_N_m", "my_N_m"))
    c, s = math.cos(math.radians(origin.yaw_deg)), math.sin(math.radians(origin.yaw_deg))
    fx, fy = c * fxm - s * fym, s * fxm + c * fym
    mx, my = c * mxm - s * mym, s * mxm + c * mym
    loaded = fz >= min_fz_N
    with np.errstate(divide="ignore", invalid="ignore"):
        rx = np.where(loaded, (my - origin.depth_m * fx) / fz, np.nan)
        ry = np.where(loaded, -(mx + origin.depth_m * fy) / fz, np.nan)
    return origin.x_m + rx, origin.y_m + ry


def sliding_window(df: pd.DataFrame, *, min_fz_N: float = DEFAULT_MIN_FZ_N,
                   speed_tolerance: float = SPEED_TOLERANCE, peak_search_fraction: float = PEAK_SEARCH_FRACTION,
                   release_smoothing_m: float = RELEASE_SMOOTHING_M, release_tolerance: float = RELEASE_TOLERANCE,
                   settle_s: float = SETTLE_S) -> SlidingWindow:
    """The part of a drag log that slides steadily, after the static peak.

    Criterion
    ---------
    1. The CNC speed is ``x_m`` differentiated over ``+-``:data:`SPEED_SMOOTHING_S`;
       the cruise speed ``V`` is its median over the samples faster than
       half its maximum, and the cruise samples are those within
       ``speed_tolerance * V`` of ``V`` (this drops the acceleration and
       deceleration ramps).
    2. The static peak is the largest ``mu`` (:func:`experimental_mu`)
       between the start of motion and the point where the CNC has covered
       ``peak_search_fraction`` of its travel.
    3. The steady level is the median ``mu`` of the cruise samples after
       the peak.
    4. The release is the first sample after the peak where ``mu``, smoothed
       over ``release_smoothing_m`` of travel at ``V``, is at most
       ``(1 + release_tolerance)`` times the steady level.
    5. Steady sliding runs from ``settle_s`` after the later of the release
       and the first cruise sample, to the last cruise sample.

    Parameters
    ----------
    df : pandas.DataFrame
        A log (:func:`read_force_log`).
    min_fz_N, speed_tolerance, peak_search_fraction, release_smoothing_m, release_tolerance, settle_s
        See the criterion; defaults are the module constants.

    Returns
    -------
    SlidingWindow

    Raises
    ------
    ValueError
        If the CNC does not move, ``mu`` is nowhere defined, or nothing is
        left after the release and settling.
    """
    for name, v in (("speed_tolerance", speed_tolerance), ("peak_search_fraction", peak_search_fraction),
                    ("release_smoothing_m", release_smoothing_m), ("release_tolerance", release_tolerance),
                    ("settle_s", settle_s)):
        if not (_is_number(v) and v >= 0):
            raise ValueError(f"sliding_window parameter {name} must be a number >= 0, got {v!r}")
    t, x = _column(df, "time_s"), _column(df, "x_m")
    mu = experimental_mu(df, min_fz_N)
    period = float(np.median(np.diff(t)))
    v = cnc_speed_m_s(df)
    if not np.nanmax(v) > 0:
        raise ValueError("the CNC does not move in this log")
    V = float(np.median(v[v > 0.5 * np.nanmax(v)]))
    cruise = np.flatnonzero(np.abs(v - V) <= speed_tolerance * V)
    if cruise.size == 0:
        raise ValueError("the CNC never holds a cruise speed in this log")
    travel = x[-1] - x[0]
    moving = np.flatnonzero(np.abs(x - x[0]) > 0)
    first_move = int(moving[0]) if moving.size else 0
    search = np.flatnonzero((np.arange(x.size) >= first_move) & (x - x[0] <= peak_search_fraction * travel)
                            & np.isfinite(mu))
    if search.size == 0:
        raise ValueError("mu is undefined where the static peak should be (is the block loaded?)")
    peak = int(search[np.argmax(mu[search])])
    after = cruise[cruise > peak]
    if after.size == 0 or not np.isfinite(mu[after]).any():
        raise ValueError("no cruise samples with a defined mu after the static peak")
    steady = float(np.nanmedian(mu[after]))
    smooth = _moving_nanmean(mu, round(release_smoothing_m / (V * period)))
    below = np.flatnonzero((np.arange(mu.size) > peak) & (smooth <= (1.0 + release_tolerance) * steady))
    release = int(below[0]) if below.size else peak + 1
    start = max(release, int(cruise[cruise > peak][0])) + int(round(settle_s / period))
    stop = int(cruise[-1]) + 1
    if start >= stop:
        raise ValueError(f"no steady sliding left after the release (start {start}, stop {stop})")
    return SlidingWindow(start, stop, peak, float(mu[peak]), steady, release, V)


def mu_on_positions(df: pd.DataFrame, x_grid_m, *, bin_m: float = POSITION_BIN_M, mu=None,
                    window: SlidingWindow | None = None, min_fz_N: float = DEFAULT_MIN_FZ_N) -> np.ndarray:
    """Mean ``mu`` in bins of CNC position.

    Parameters
    ----------
    df : pandas.DataFrame
        A log with ``x_m`` (and ``fx_N``, ``fz_N`` unless ``mu`` is given).
    x_grid_m : array_like
        Bin centres, m; each bin is ``[c - bin_m / 2, c + bin_m / 2)``.
    bin_m : float, optional
        Bin width, default :data:`POSITION_BIN_M` (1 mm).
    mu : array_like, optional
        Values to average, one per sample; default :func:`experimental_mu`.
    window : SlidingWindow, optional
        Only samples in it; default all.
    min_fz_N : float, optional
        For the default ``mu``.

    Returns
    -------
    numpy.ndarray
        One mean per bin, NaN for a bin without a finite sample.
    """
    if not (_is_number(bin_m) and bin_m > 0):
        raise ValueError(f"bin_m must be a positive number, got {bin_m!r}")
    centres = np.asarray(x_grid_m, dtype=np.float64)
    if centres.ndim != 1 or not np.all(np.isfinite(centres)):
        raise ValueError("x_grid_m must be a 1-D array of finite positions")
    x = _column(df, "x_m")
    values = experimental_mu(df, min_fz_N) if mu is None else np.asarray(mu, dtype=np.float64)
    if values.shape != x.shape:
        raise ValueError(f"mu has shape {values.shape}, the log {x.shape}")
    use = np.isfinite(values)
    if window is not None:
        use &= window.mask(x.size)
    xs, vs = x[use], values[use]
    order = np.argsort(xs, kind="stable")
    xs, vs = xs[order], vs[order]
    cs = np.concatenate([[0.0], np.cumsum(vs)])
    lo = np.searchsorted(xs, centres - 0.5 * bin_m, side="left")
    hi = np.searchsorted(xs, centres + 0.5 * bin_m, side="left")
    count = hi - lo
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.where(count > 0, (cs[hi] - cs[lo]) / np.maximum(count, 1), np.nan)


def trend_line(curves) -> np.ndarray:
    """The thesis's trend line: the mean over speeds of ``mu`` at each position.

    Parameters
    ----------
    curves : sequence of array_like
        One :func:`mu_on_positions` curve per speed, all on the same grid.

    Returns
    -------
    numpy.ndarray
        The mean of the finite values at each position (NaN where none is).
    """
    arrays = [np.asarray(c, dtype=np.float64) for c in curves]
    if not arrays:
        raise ValueError("trend_line needs at least one curve")
    if any(a.ndim != 1 for a in arrays) or len({a.size for a in arrays}) != 1:
        raise ValueError(f"curves must be 1-D and of one length, got shapes {[a.shape for a in arrays]}")
    stack = np.vstack(arrays)
    finite = np.isfinite(stack)
    count = finite.sum(axis=0)
    total = np.where(finite, stack, 0.0).sum(axis=0)
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.where(count > 0, total / np.maximum(count, 1), np.nan)
