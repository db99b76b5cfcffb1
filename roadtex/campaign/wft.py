"""Reading wheel-force-transducer logs (``wft_csv``) and turning them into run series.

A WFT log is a CSV with a header row: ``time_s`` and, per wheel ``w``, the
channels ``{w}_fx_N, {w}_fy_N, {w}_fz_N, {w}_mx_N_m, {w}_my_N_m, {w}_mz_N_m,
{w}_angle_rad`` (docs/formats.md). Real logs come from users, so the reader
trusts nothing: every defect stops it with an :class:`~roadtex.errors.InputError`
naming the file, the column and the row or time at fault.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd

from roadtex.errors import InputError

TIME_COLUMN = "time_s"
DISTANCE_COLUMN = "distance_m"
WFT_CHANNELS = ("fx_N", "fy_N", "fz_N", "mx_N_m", "my_N_m", "mz_N_m")
ANGLE_CHANNEL = "angle_rad"
# Suffix of a wheel's centre position along the section in a run series.
POSITION_CHANNEL = "x_m"

# An interval longer than this many sample periods is a gap (lost samples), not jitter:
# a single dropped sample already makes an interval of 2 periods.
GAP_PERIODS = 1.5
# 0.1 s at 2 kHz, about one wheel-hop period (10-15 Hz): a shorter log is a truncated file, not a run.
DEFAULT_MIN_SAMPLES = 200
# Two samples are the fewest from which a sampling rate can be measured at all.
_FEWEST_SAMPLES = 2
_KMH_PER_M_S = 3.6


def wheel_channels(wheel: str) -> list[str]:
    """The seven channels of one wheel, in file order."""
    return [f"{wheel}_{c}" for c in WFT_CHANNELS] + [f"{wheel}_{ANGLE_CHANNEL}"]


def wft_columns(wheels) -> list[str]:
    """Columns of a WFT log, in file order: ``time_s``, then each wheel's seven channels.

    Parameters
    ----------
    wheels : sequence of str
        Wheel names, as in the manifest's ``metadata.wheels``.
    """
    columns = [TIME_COLUMN]
    for w in wheels:
        columns += wheel_channels(w)
    return columns


def _row(i: int) -> str:
    # Users open logs in editors and spreadsheets: give the file line as well (the header is line 1).
    return f"data row {i + 1} (file line {i + 2})"


def read_wft_csv(path, wheels, sample_rate_Hz: float, rate_tolerance: float = 1e-3,
                 min_samples: int = DEFAULT_MIN_SAMPLES) -> pd.DataFrame:
    """Read and validate a wheel-force-transducer log.

    Parameters
    ----------
    path : path-like
        The CSV file.
    wheels : sequence of str
        Wheel names whose seven channels must be present.
    sample_rate_Hz : float
        The manifest's sampling rate; the file's time column must agree.
    rate_tolerance : float
        Largest accepted relative difference between the file's rate (from the
        median sampling interval) and ``sample_rate_Hz``.
    min_samples : int
        Fewest rows accepted.

    Returns
    -------
    pandas.DataFrame
        All columns of the file (extra columns are kept, numeric where they
        parse), the required ones as float64.

    Raises
    ------
    InputError
        Missing file; unreadable or empty CSV; a missing column; a
        non-numeric or non-finite value; time not strictly increasing; a
        sampling rate off the manifest's; a gap longer than 1.5 sample
        periods; fewer than ``min_samples`` rows.
    ValueError
        Bad arguments (not the file's fault).
    """
    if not (np.isfinite(sample_rate_Hz) and sample_rate_Hz > 0):
        raise ValueError(f"sample_rate_Hz must be positive, got {sample_rate_Hz}")
    if not rate_tolerance >= 0:
        raise ValueError(f"rate_tolerance must be >= 0, got {rate_tolerance}")
    if int(min_samples) < _FEWEST_SAMPLES:
        raise ValueError(f"min_samples must be at least {_FEWEST_SAMPLES}, got {min_samples}")
    path = Path(path)
    if not path.is_file():
        raise InputError(path, "file", "wheel-force-transducer log not found")
    try:
        # As text first, so that a bad value can be reported as written rather than as NaN.
        raw = pd.read_csv(path, dtype=str, keep_default_na=False, skipinitialspace=True)
    except pd.errors.EmptyDataError:
        raise InputError(path, "file", "is empty (expected a header row and data rows)") from None
    except (pd.errors.ParserError, UnicodeDecodeError) as exc:
        raise InputError(path, "file", f"is not a readable CSV: {str(exc).strip()}") from None
    raw.columns = [str(c).strip() for c in raw.columns]
    expected = wft_columns(wheels)
    missing = [c for c in expected if c not in raw.columns]
    if missing:
        raise InputError(path, missing[0], f"column missing; expected columns {expected}")
    out = {}
    for name in raw.columns:
        if name in expected:
            values = pd.to_numeric(raw[name], errors="coerce").to_numpy(dtype=np.float64)
            bad = np.flatnonzero(~np.isfinite(values))
            if bad.size:
                i = int(bad[0])
                raise InputError(path, name, f"value {raw[name].iloc[i]!r} in {_row(i)} is not a finite number")
            out[name] = values
        else:
            try:
                out[name] = pd.to_numeric(raw[name])
            except (ValueError, TypeError):
                out[name] = raw[name]
    df = pd.DataFrame(out, columns=list(raw.columns))
    n = len(df)
    if n < int(min_samples):
        raise InputError(path, TIME_COLUMN, f"{n} samples, fewer than the {int(min_samples)} required")
    t = df[TIME_COLUMN].to_numpy()
    dt = np.diff(t)
    back = np.flatnonzero(dt <= 0)
    if back.size:
        i = int(back[0]) + 1
        written = raw[TIME_COLUMN]
        raise InputError(path, TIME_COLUMN, f"not strictly increasing at {_row(i)}: "
                                            f"{written.iloc[i]} s follows {written.iloc[i - 1]} s")
    rate_Hz = 1.0 / float(np.median(dt))
    if abs(rate_Hz / sample_rate_Hz - 1.0) > rate_tolerance:
        raise InputError(path, TIME_COLUMN, f"sampling rate {rate_Hz:.6g} Hz differs from the manifest's "
                                            f"sample_rate_Hz {sample_rate_Hz:.6g} Hz by more than "
                                            f"{rate_tolerance:.3g} (relative)")
    gaps = np.flatnonzero(dt > GAP_PERIODS / sample_rate_Hz)
    if gaps.size:
        i = int(gaps[0])
        raise InputError(path, TIME_COLUMN, f"gap of {dt[i]:.6g} s ({dt[i] * sample_rate_Hz:.3g} sample periods) "
                                            f"after time {t[i]:.6f} s, {_row(i)}; samples are missing")
    return df


def measured_series(df: pd.DataFrame, metadata: dict) -> pd.DataFrame:
    """A WFT log as a run series, the format the simulations write.

    The towing vehicle runs at constant speed, so the distance travelled is
    ``x_start_m + speed_kmh / 3.6 * (time_s - time_s[0])``; the wheels share an
    axle, so every ``{w}_x_m`` equals it.

    Parameters
    ----------
    df : pandas.DataFrame
        A log as returned by :func:`read_wft_csv`.
    metadata : dict
        The measurement's manifest metadata; uses ``speed_kmh``,
        ``x_start_m`` (section x of the wheel centres at the first sample)
        and ``wheels``.

    Returns
    -------
    pandas.DataFrame
        Columns ``time_s``, ``distance_m``, then per wheel ``{w}_x_m`` and its
        seven channels.
    """
    missing = [k for k in ("speed_kmh", "x_start_m", "wheels") if k not in metadata]
    if missing:
        raise ValueError(f"WFT metadata lacks {missing[0]!r}")
    wheels = list(metadata["wheels"])
    absent = [c for c in wft_columns(wheels) if c not in df.columns]
    if absent:
        raise ValueError(f"WFT log lacks column {absent[0]!r}")
    t = df[TIME_COLUMN].to_numpy(dtype=np.float64)
    distance = float(metadata["x_start_m"]) + float(metadata["speed_kmh"]) / _KMH_PER_M_S * (t - t[0])
    out = {TIME_COLUMN: t, DISTANCE_COLUMN: distance}
    for w in wheels:
        out[f"{w}_{POSITION_CHANNEL}"] = distance.copy()
        for c in wheel_channels(w):
            out[c] = df[c].to_numpy(dtype=np.float64)
    return pd.DataFrame(out)


def measured_run(campaign, measurement) -> tuple[pd.DataFrame, dict]:
    """A campaign's WFT measurement as a run series and its run metadata.

    Parameters
    ----------
    campaign : roadtex.campaign.manifest.Campaign
    measurement : roadtex.campaign.manifest.Measurement
        A ``wheel_force_transducer`` measurement.

    Returns
    -------
    series : pandas.DataFrame
        See :func:`measured_series`.
    meta : dict
        The keys simulations write (``vehicle`` is ``"measured"``; road and tyre
        resolutions are None), the section's segments and the log's metadata
        (``brake``: ``free``, or ``locked`` for a locked-wheel skid run).
    """
    if measurement.instrument != "wheel_force_transducer":
        raise InputError(campaign.manifest_path, f"measurements[{measurement.id}].instrument",
                         f"expected wheel_force_transducer, got {measurement.instrument}")
    md = measurement.metadata
    df = read_wft_csv(measurement.path, md["wheels"], md["sample_rate_Hz"])
    series = measured_series(df, md)
    meta = {
        "vehicle": "measured", "measured_vehicle": md["vehicle"], "measurement": measurement.id,
        "file": str(measurement.path), "section": measurement.section, "road_resolution_mm": None,
        "tyre_resolution": None, "speed_kmh": float(md["speed_kmh"]), "sample_rate_Hz": float(md["sample_rate_Hz"]),
        "wheels": list(md["wheels"]), "measured_wheel": md["wheel_on_section"], "repeat": int(md["repeat"]),
        "x_start_m": float(md["x_start_m"]), "brake": md.get("brake", "free"),
        "segments": [dict(s) for s in campaign.sections[measurement.section]["segments"]],
        "stable": True, "message": "measured",
    }
    return series, meta
