"""Residual signatures: the statistics that tell one physical cause from another.

Pure functions on 1-D arrays sampled on a common axis (distance, time, wheel
angle or scan position; see ``../shared/notes/diagnosis.md`` for which cause
shows which signature). None of them knows where the data came from.

* :func:`whiteness` -- normalised autocorrelation of a residual against the
  99 % band ``+-2.58 / sqrt(N)`` (Ljung): a white residual holds no
  unmodelled structure.
* :func:`lag_by_xcorr` -- the delay that best aligns a prediction with a
  measurement (a sensor lag is constant in time at every speed; a tyre
  relaxation length is constant in distance).
* :func:`gain_and_offset` -- least-squares ``measured ~ g * predicted + b``:
  a residual proportional to the prediction is a gain error.
* :func:`segment_energy` -- the residual's mean square per labelled segment
  relative to the whole: localisation (ramps, joints, paving).
* :func:`order_spectrum` -- the residual's amplitude at wheel orders (per
  revolution) from an angle-sampled signal: run-out and non-uniformity lie at
  orders 1 and 2.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

__all__ = ["WHITENESS_Z99", "gain_and_offset", "lag_by_xcorr", "order_spectrum", "parabola_vertex", "segment_energy",
           "whiteness"]

#: Two-sided 99 % quantile of the standard normal: the whiteness band is
#: ``+-WHITENESS_Z99 / sqrt(N)`` (Ljung, System Identification, 1999, sec. 16.6).
WHITENESS_Z99 = 2.5758


def _finite_pair(a, b):
    a = np.asarray(a, dtype=np.float64)
    b = np.asarray(b, dtype=np.float64)
    if a.shape != b.shape or a.ndim != 1:
        raise ValueError(f"expected two 1-D arrays of one length, got shapes {a.shape} and {b.shape}")
    use = np.isfinite(a) & np.isfinite(b)
    return a[use], b[use]


def whiteness(residual, max_lag: int = 25) -> dict:
    """Normalised autocorrelation of a residual at lags 1..max_lag against the 99 % band.

    Parameters
    ----------
    residual : array_like
        Uniformly sampled; non-finite samples are dropped (so sample at a
        step where the gaps are few).
    max_lag : int

    Returns
    -------
    dict
        ``acf`` (lags 1..max_lag), ``band`` (``2.58 / sqrt(N)``),
        ``fraction_outside`` (share of lags outside the band; about 1 % for
        white noise) and ``white`` (no more than ``max(1, 5 %)`` of the lags
        outside).
    """
    r = np.asarray(residual, dtype=np.float64)
    r = r[np.isfinite(r)]
    if r.size < 4 * max_lag or max_lag < 1:
        raise ValueError(f"whiteness needs at least {4 * max_lag} finite samples for {max_lag} lags, got {r.size}")
    r = r - r.mean()
    denom = float(np.dot(r, r))
    if denom == 0:
        raise ValueError("the residual is identically zero")
    acf = np.array([np.dot(r[:-k], r[k:]) / denom for k in range(1, max_lag + 1)])
    band = WHITENESS_Z99 / math.sqrt(r.size)
    outside = int(np.sum(np.abs(acf) > band))
    return {"acf": acf, "band": band, "fraction_outside": outside / max_lag,
            "white": outside <= max(1, int(0.05 * max_lag))}


def parabola_vertex(x3, y3) -> tuple[float, float]:
    """The parabola through three points of increasing ``x``: its vertex, kept within ``x3[0]..x3[2]``,
    and its curvature ``a`` (``y = a x^2 + b x + c``; ``a > 0``: a minimum, ``a < 0``: a maximum,
    ``a == 0``: none, the middle point returned).

    The refinement of every grid search here: a sum of squares around its smallest value, a
    correlation around its peak.
    """
    (x0, x1, x2), (y0, y1, y2) = (float(v) for v in x3), (float(v) for v in y3)
    if not x0 < x1 < x2:
        raise ValueError(f"parabola_vertex needs increasing x, got {[x0, x1, x2]}")
    d = (x0 - x1) * (x0 - x2) * (x1 - x2)
    a = (x2 * (y1 - y0) + x1 * (y0 - y2) + x0 * (y2 - y1)) / d
    b = (x2 * x2 * (y0 - y1) + x1 * x1 * (y2 - y0) + x0 * x0 * (y1 - y2)) / d
    if a == 0 or not math.isfinite(a):
        return x1, 0.0
    return float(min(max(-b / (2 * a), x0), x2)), float(a)


def lag_by_xcorr(measured, predicted, step: float, max_lag: float) -> dict:
    """The shift of ``predicted`` that best matches ``measured`` (positive: the measurement lags).

    Cross-correlation of the mean-removed signals over shifts up to
    ``max_lag``, refined by a parabola through the peak and its neighbours.

    Parameters
    ----------
    measured, predicted : array_like
        Same uniform axis of step ``step``.
    step : float
        Axis step (s or m).
    max_lag : float
        Largest shift searched, in axis units.

    Returns
    -------
    dict
        ``lag`` (axis units), ``peak`` (normalised correlation at the peak)
        and ``at_limit`` (the peak sits on the searched range's edge).
    """
    m, p = _finite_pair(measured, predicted)
    if not (step > 0 and max_lag > 0):
        raise ValueError("step and max_lag must be positive")
    k_max = int(round(max_lag / step))
    if m.size < 2 * k_max + 4:
        raise ValueError(f"{m.size} samples are too few for shifts of +-{k_max} samples")
    m = m - m.mean()
    p = p - p.mean()
    lags = np.arange(-k_max, k_max + 1)
    corr = np.empty(lags.size)
    for i, k in enumerate(lags):
        a, b = (m[k:], p[:m.size - k]) if k >= 0 else (m[:k], p[-k:])
        corr[i] = np.dot(a, b) / math.sqrt(max(np.dot(a, a) * np.dot(b, b), 1e-300))
    j = int(np.argmax(corr))
    frac = 0.0
    if 0 < j < lags.size - 1:
        vertex, a = parabola_vertex((-1.0, 0.0, 1.0), corr[j - 1:j + 2])
        frac = vertex if a < 0 else 0.0
    return {"lag": float((lags[j] + frac) * step), "peak": float(corr[j]),
            "at_limit": j in (0, lags.size - 1)}


def gain_and_offset(measured, predicted) -> dict:
    """Least squares ``measured = gain * predicted + offset`` with standard errors.

    Returns
    -------
    dict
        ``gain``, ``gain_se``, ``offset``, ``offset_se``, ``n``.
    """
    m, p = _finite_pair(measured, predicted)
    if m.size < 3 or np.ptp(p) == 0:
        raise ValueError("a gain needs at least 3 samples of a varying prediction")
    A = np.column_stack([p, np.ones_like(p)])
    coef, *_ = np.linalg.lstsq(A, m, rcond=None)
    resid = m - A @ coef
    s2 = float(resid @ resid) / max(m.size - 2, 1)
    cov = np.linalg.inv(A.T @ A) * s2
    return {"gain": float(coef[0]), "gain_se": float(math.sqrt(cov[0, 0])), "offset": float(coef[1]),
            "offset_se": float(math.sqrt(cov[1, 1])), "n": int(m.size)}


def segment_energy(residual, labels: Sequence) -> dict:
    """Mean square residual per segment label, relative to the whole record's.

    A ratio well above 1 localises the residual in that segment (a ramp, a
    joint); a broadband cause spread over the run gives ratios near 1.

    Returns
    -------
    dict
        ``label -> {"ratio": ..., "share": ..., "n": ...}`` where ``share``
        is the segment's part of the total squared residual.
    """
    r = np.asarray(residual, dtype=np.float64)
    lab = np.asarray(labels)
    if lab.shape != r.shape:
        raise ValueError(f"labels have shape {lab.shape}, the residual {r.shape}")
    use = np.isfinite(r)
    total = float(np.sum(r[use] ** 2))
    mean_all = total / max(int(use.sum()), 1)
    if mean_all == 0:
        raise ValueError("the residual is identically zero")
    out = {}
    for name in dict.fromkeys(lab[use].tolist()):
        sel = use & (lab == name)
        ms = float(np.mean(r[sel] ** 2))
        out[name] = {"ratio": ms / mean_all, "share": float(np.sum(r[sel] ** 2)) / total, "n": int(sel.sum())}
    return out


def order_spectrum(residual, angle_rad, orders=(1, 2, 3, 4)) -> dict:
    """Amplitude and phase of a residual at wheel orders, by least squares on the wheel angle.

    ``r(theta) ~ sum_k a_k cos(k theta + phi_k)``, fitted jointly with an
    offset; a run-out of the tyre shows at orders 1 and 2 and is phase-locked
    to the angle (the same phase on every run of one wheel).

    Returns
    -------
    dict
        ``order -> {"amplitude": ..., "phase_rad": ...}`` and ``"rms_rest"``:
        the rms of what the orders leave.
    """
    r, th = _finite_pair(residual, angle_rad)
    orders = [int(k) for k in orders]
    if r.size < 2 * len(orders) + 4:
        raise ValueError("too few samples for the orders asked")
    cols = [np.ones_like(th)]
    for k in orders:
        cols += [np.cos(k * th), np.sin(k * th)]
    A = np.column_stack(cols)
    coef, *_ = np.linalg.lstsq(A, r, rcond=None)
    out = {}
    for i, k in enumerate(orders):
        c, s = coef[1 + 2 * i], coef[2 + 2 * i]
        # a cos(k th + phi) = a cos phi cos(k th) - a sin phi sin(k th)
        out[k] = {"amplitude": float(math.hypot(c, s)), "phase_rad": float(math.atan2(-s, c))}
    out["rms_rest"] = float(np.sqrt(np.mean((r - A @ coef) ** 2)))
    return out
