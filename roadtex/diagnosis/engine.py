"""Named causes as small parametric extensions, fitted on training cases and judged on held-out ones.

A *case* is one measured record with the model's prediction on a common,
uniform axis (:class:`Case`). A *candidate* is a named physical cause with a
predicted signature and a model extension of few parameters
(:class:`Candidate`): fit it on the training cases, apply it to the held-out
ones, and compare the Eq. 22 error before and after.

Selection (:func:`diagnose`), after Kennedy and O'Hagan's discrepancy view
with a named, parametric discrepancy (``../shared/notes/diagnosis.md``):

1. every candidate is fitted on the training cases only;
2. its gain on each held-out case is the Eq. 22 error before minus after;
3. it passes when the mean gain exceeds ``z`` standard errors of the
   case-to-case spread of the gains (the spread between repeats and speeds
   is the noise floor) and ``min_gain_pct``. With few held-out cases this
   is a screening threshold, not a calibrated test (two held-out repeats
   give the standard error one degree of freedom, and a round picks the
   best of several candidates): the false-claim rate is measured instead,
   by null trials (tests, bench/diagnosis_bench.py), and every candidate
   must also pass its own credibility check (:meth:`Candidate.check`);
4. a named cause must also beat the *baseline re-fit* of the model's own
   parameters (:class:`LinearisedRefit`; mis-calibration is always a
   candidate, and is accepted as the finding when it gains most);
5. the best passing cause is accepted and applied to every case, and the
   search repeats on the new residual until nothing passes.

The engine knows nothing of vehicles or friction beyond what a case carries;
stage-specific candidates and the construction of cases live with the
stages.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Sequence

import numpy as np

from roadtex.diagnosis import signatures
from roadtex.tables.percentage_error import percentage_error

__all__ = ["Candidate", "Case", "Crosstalk", "Fixed", "Gain", "LinearisedRefit", "Recalibration", "SegmentScale",
           "TimeLag", "Verdict", "diagnose", "heldout_errors"]

#: Default significance of a held-out gain in standard errors of the mean gain
#: (the one-sided 99 % point of a normal; a screening threshold with few held-out cases).
DEFAULT_Z = 2.33
#: Default smallest mean held-out gain worth a claim, percentage points of Eq. 22.
DEFAULT_MIN_GAIN_PCT = 0.2


@dataclasses.dataclass
class Case:
    """One measured record and the model's prediction on a common uniform axis.

    Attributes
    ----------
    case_id : str
    training : bool
        Whether the case may be used to fit candidates.
    step : float
        Axis step (m of distance, or s, or m of scan position).
    measured, predicted : ndarray
        Same length; NaN where undefined.
    time_step_s : float or None
        Time per axis step (distance step over speed): candidates acting in
        time (a sensor lag) need it.
    labels : ndarray or None
        Segment label per sample (localised candidates need it).
    meta : dict
        Free-form (speed, repeat...).
    """

    case_id: str
    training: bool
    step: float
    measured: np.ndarray
    predicted: np.ndarray
    time_step_s: float | None = None
    labels: np.ndarray | None = None
    meta: dict = dataclasses.field(default_factory=dict)

    def __post_init__(self):
        self.measured = np.asarray(self.measured, dtype=np.float64)
        self.predicted = np.asarray(self.predicted, dtype=np.float64)
        if self.measured.shape != self.predicted.shape or self.measured.ndim != 1:
            raise ValueError(f"case {self.case_id}: measured and predicted must be 1-D arrays of one length")
        if self.labels is not None:
            self.labels = np.asarray(self.labels)
            if self.labels.shape != self.measured.shape:
                raise ValueError(f"case {self.case_id}: labels must match the signals' length")

    def with_prediction(self, predicted) -> Case:
        return dataclasses.replace(self, predicted=np.asarray(predicted, dtype=np.float64))

    def error_pct(self, predicted=None) -> float:
        return float(heldout_errors([self], [self.predicted if predicted is None else predicted])[0])


class Candidate:
    """A named cause: ``fit`` on training cases, ``apply`` to any case.

    Subclasses set :attr:`name`, :attr:`signature` (what evidence names it) and
    :attr:`region` (a segment label its effect is confined to, or None).
    """

    name = "candidate"
    signature = ""
    region: str | None = None
    #: False: the candidate is scored (and, as the baseline, bars named causes) but cannot be accepted.
    acceptable = True

    def fit(self, cases: Sequence[Case]) -> dict:  # pragma: no cover - interface
        raise NotImplementedError

    def apply(self, case: Case, params: dict) -> np.ndarray:  # pragma: no cover - interface
        raise NotImplementedError

    def update(self, case: Case, params: dict) -> Case:
        """The case with this cause applied, for the next round (extensions with a state override it)."""
        return case.with_prediction(self.apply(case, params))

    def reach(self, cases: Sequence[Case], params: dict) -> list[dict] | None:
        """Parameter sets at the edges of the cause's credible range, or None (not assessed).

        The engine applies each to the held-out cases: when none moves their
        Eq. 22 error by more than the smallest gain worth a claim, the runs
        cannot show this cause whatever its size (``Verdict.reach_pct``,
        ``Verdict.observable``), which is a statement about the experiment,
        not that the cause is absent. ``cases`` are the training cases and
        ``params`` their fit (a candidate may build the sets around it).
        """
        return None

    def check(self, cases: Sequence[Case], params: dict) -> str | None:
        """Why the fitted cause is not credible (its signature fails, its parameters are unphysical), or None.

        A candidate that gains on held-out data but fails its own signature
        test is not a finding: a sensor gain that differs between segments is
        model-form error, a friction coefficient of 4 is not a friction change.
        """
        return None


def _pooled(cases, region=None):
    m, p = [], []
    for c in cases:
        use = np.isfinite(c.measured) & np.isfinite(c.predicted)
        if region is not None:
            if c.labels is None:
                continue
            use &= c.labels == region
        m.append(c.measured[use])
        p.append(c.predicted[use])
    if not m or sum(x.size for x in m) < 3:
        raise ValueError("too few samples to fit")
    return np.concatenate(m), np.concatenate(p)


def _autocorrelation(x: np.ndarray, max_lag: int) -> np.ndarray:
    """Sample autocorrelation at lags 1..max_lag (FFT, mean not removed: the fits go through the origin)."""
    x = np.where(np.isfinite(x), x, 0.0)
    n = x.size
    f = np.fft.rfft(x, 2 * n)
    acf = np.fft.irfft(f * np.conj(f))[: max_lag + 1]
    return acf[1:] / max(float(acf[0]), 1e-300)


def _correlation_inflation(resid: np.ndarray, regressor: np.ndarray) -> float:
    """Variance inflation of a least-squares coefficient when residual and regressor are both
    correlated along the axis: ``1 + 2 sum_k rho_e(k) rho_x(k)`` (Bartlett), summed while the
    products stay positive.

    The residuals of a measured record on a 1 mm grid are far from white
    (interpolated noise, unmodelled dynamics), so the textbook standard error
    is too small (tests check the inflated one against the spread of fits over
    simulated records).
    """
    n = min(resid.size, regressor.size)
    if n < 3:
        return 1.0
    lags = max(1, min(n // 4, 2000))
    prod = _autocorrelation(resid, lags) * _autocorrelation(regressor, lags)
    stop = np.flatnonzero(prod <= 0)
    total = float(prod[: stop[0] if stop.size else prod.size].sum())
    return 1.0 + 2.0 * max(total, 0.0)


def _within_factor(value: float, ref: float, ratio: float) -> bool:
    """``value`` lies on the same side of 0 as ``ref`` and within a factor ``ratio`` of it."""
    lo, hi = sorted((ref / ratio, ref * ratio))
    return lo <= value <= hi


def _scale(m: np.ndarray, p: np.ndarray) -> tuple[float, float]:
    """Least-squares ``m = g p`` (through the origin) and the standard error of ``g``
    (inflated for the residual's correlation, :func:`_correlation_inflation`)."""
    pp = float(np.dot(p, p))
    if not pp > 0:
        raise ValueError("the regressor is identically zero")
    g = float(np.dot(m, p) / pp)
    resid = m - g * p
    var = float(resid @ resid) / max(m.size - 1, 1) / pp * _correlation_inflation(resid, p)
    return g, math.sqrt(var)


class Fixed(Candidate):
    """A candidate with parameters fitted elsewhere (another channel's training cases): scored, not re-fitted.

    One road profile or one tyre explains every channel: fitted where the
    cause shows first (the vertical force for heights), it is then judged on
    the other channels as it is.
    """

    def __init__(self, candidate: Candidate, params: dict, note: str):
        self.candidate, self.params, self.note = candidate, dict(params), note
        self.name, self.region = candidate.name, candidate.region
        self.signature = f"{candidate.signature} ({note})"

    def fit(self, cases):
        return dict(self.params)

    def apply(self, case, params):
        return self.candidate.apply(case, params)

    def update(self, case, params):
        return self.candidate.update(case, params)

    def check(self, cases, params):
        return self.candidate.check(cases, params)


class Recalibration(Candidate):
    """Baseline re-fit: a global gain and offset of the prediction (mis-calibration)."""

    name = "baseline_refit"
    signature = "residual proportional to the prediction everywhere, plus a constant"

    def fit(self, cases):
        m, p = _pooled(cases)
        g = signatures.gain_and_offset(m, p)
        return {"gain": g["gain"], "gain_se": g["gain_se"], "offset": g["offset"], "offset_se": g["offset_se"]}

    def apply(self, case, params):
        return params["gain"] * case.predicted + params["offset"]


class LinearisedRefit(Candidate):
    """Re-fit of the baseline model's own parameters, linearised (mis-calibration).

    Each case carries, in ``meta["sensitivities"]``, the change of its
    prediction when one model parameter is perturbed (a re-simulation with,
    for example, the tyre's radial stiffness 10 % higher, minus the
    prediction). The re-fit is ``predicted + sum_j a_j * sensitivity_j``
    with the ``a_j`` fitted by least squares: a named cause must explain the
    residual better than re-tuning the parameters the model already has.
    """

    name = "baseline_refit"
    signature = "residual in the span of the model's parameter sensitivities"

    def __init__(self, parameters: Sequence[str], bounds: dict | None = None):
        self.parameters = list(parameters)
        if not self.parameters:
            raise ValueError("a linearised re-fit needs at least one parameter")
        # Coefficient ranges the physical parameters can credibly take (a tyre 4 times stiffer is not a
        # mis-calibration, a friction coefficient of 4 not a friction change).
        self.bounds = dict(bounds or {})

    def check(self, cases, params):
        out = [f"{p} = {params[p]:.3g} outside [{lo:.3g}, {hi:.3g}]" for p, (lo, hi) in self.bounds.items()
               if not lo <= params[p] <= hi]
        return ("unphysical: " + "; ".join(out)) if out else None

    def reach(self, cases, params):
        # Each bounded coefficient at either end of its credible range, the others at 0; with several,
        # also all at their lower and all at their upper ends, and the training fit's direction stretched
        # to the bounds (one coefficient at a time understates what many terms together can do).
        bounded = [p for p in self.parameters if p in self.bounds]
        if not bounded:
            return None
        zero = dict.fromkeys(self.parameters, 0.0)
        probes = [{**zero, p: float(v)} for p in bounded for v in self.bounds[p]]
        if len(bounded) > 1:
            probes += [{**zero, **{p: float(self.bounds[p][k]) for p in bounded}} for k in (0, 1)]
            a = np.array([params[p] for p in bounded])
            limits = [(self.bounds[p][1] if v > 0 else self.bounds[p][0]) / v for p, v in zip(bounded, a) if v != 0]
            scale = min((t for t in limits if t > 0), default=None)
            if scale is not None and math.isfinite(scale):
                probes.append({**zero, **{p: float(scale * v) for p, v in zip(bounded, a)}})
        return probes

    def _design(self, case):
        try:
            sens = case.meta["sensitivities"]
            return np.column_stack([np.asarray(sens[p], dtype=np.float64) for p in self.parameters])
        except KeyError as err:
            raise ValueError(f"case {case.case_id} has no sensitivity {err}") from err

    def fit(self, cases):
        rows, rhs = [], []
        for c in cases:
            X = self._design(c)
            use = np.isfinite(c.measured) & np.isfinite(c.predicted) & np.all(np.isfinite(X), axis=1)
            rows.append(X[use])
            rhs.append((c.measured - c.predicted)[use])
        X, y = np.vstack(rows), np.concatenate(rhs)
        a, *_ = np.linalg.lstsq(X, y, rcond=None)
        resid = y - X @ a
        s2 = float(resid @ resid) / max(y.size - len(a), 1)
        cov = np.linalg.pinv(X.T @ X) * s2
        # Each coefficient's variance inflated with its own regressor's correlation.
        infl = [_correlation_inflation(resid, X[:, i]) for i in range(X.shape[1])]
        return {**{p: float(v) for p, v in zip(self.parameters, a)},
                **{f"{p}_se": float(math.sqrt(max(cov[i, i] * infl[i], 0.0))) for i, p in enumerate(self.parameters)}}

    def apply(self, case, params):
        return case.predicted + self._design(case) @ np.array([params[p] for p in self.parameters])


class Gain(Candidate):
    """A transducer channel reading ``gain`` times the load (calibration error of the sensor).

    Signature check: the departure from 1 of the gain fitted inside each
    segment (training cases, labels with at least ``min_samples``), of the
    gain of the mean-removed signals and of the gain of the runs' mean loads
    must each lie within a factor ``ratio`` of the global gain's departure, on
    the same side: a transducer does not know which surface it is on and
    scales the static load as it scales the fluctuation, while model-form
    error confined to a segment, or in the dynamic amplitude only, makes these
    gains disagree.
    """

    name = "sensor_gain"
    signature = "residual proportional to the prediction, no offset, the same gain in every segment"

    def __init__(self, ratio: float = 2.0, min_samples: int = 100):
        if not ratio > 1:
            raise ValueError(f"ratio must be > 1, got {ratio!r}")
        self.ratio, self.min_samples = float(ratio), int(min_samples)

    def fit(self, cases):
        g, se = _scale(*_pooled(cases))
        out = {"gain": g, "gain_se": se}
        # A transducer scales the static load and the fluctuation alike; a model whose dynamic
        # amplitude is off (a rougher simulated road) changes only the fluctuation.
        means_m, means_p, fl_m, fl_p = [], [], [], []
        for c in cases:
            m, p = _pooled([c])
            means_m.append(m.mean())
            means_p.append(p.mean())
            fl_m.append(m - m.mean())
            fl_p.append(p - p.mean())
        out["gain[fluctuation]"] = _scale(np.concatenate(fl_m), np.concatenate(fl_p))[0]
        out["gain[static]"] = _scale(np.asarray(means_m), np.asarray(means_p))[0]
        labels = sorted({str(v) for c in cases if c.labels is not None for v in np.unique(c.labels)} - {""})
        for lab in labels:
            try:
                m, p = _pooled(cases, lab)
            except ValueError:
                continue
            if m.size >= self.min_samples:
                out[f"gain[{lab}]"] = _scale(m, p)[0]
        return out

    def check(self, cases, params):
        g = params["gain"]
        off = {k: v for k, v in params.items()
               if k.startswith("gain[") and not _within_factor(v - 1.0, g - 1.0, self.ratio)}
        if off:
            return (f"the gain differs between segments ({', '.join(f'{k} {v:.3g}' for k, v in off.items())} "
                    f"against {g:.3g}): not a sensor gain")
        return None

    def apply(self, case, params):
        return params["gain"] * case.predicted


class Crosstalk(Candidate):
    """The transducer leaks ``coefficient`` times another channel's load into this one.

    The case carries the other channel's prediction in ``meta["cross"][source]``.
    Signature check, as for a gain: the coefficient fitted on the runs' mean
    loads, on the mean-removed signals and inside each segment (training
    cases, labels with at least ``min_samples``) must agree within a factor
    ``ratio``, on the same side (a leak passes the static and the dynamic load
    alike and does not know the surface it is on: a residual that follows the
    source's load on one segment only, as a moment from joints struck at an
    angle follows Fx over a misplaced block, is the road's), and
    ``|coefficient|`` must stay under ``max_coefficient`` (1-5 % is typical of
    transducers).
    """

    signature = "residual proportional to another channel's load, its static and dynamic parts alike"

    def __init__(self, source: str, max_coefficient: float = 0.1, ratio: float = 2.0, min_samples: int = 100):
        self.source, self.max_coefficient, self.ratio = source, float(max_coefficient), float(ratio)
        self.min_samples = int(min_samples)
        self.name = f"crosstalk[{source}]"

    def _source(self, case):
        try:
            return np.asarray(case.meta["cross"][self.source], dtype=np.float64)
        except KeyError as err:
            raise ValueError(f"case {case.case_id} carries no {self.source} prediction") from err

    def fit(self, cases):
        r, q, r_mean, q_mean, r_fl, q_fl, lab = [], [], [], [], [], [], []
        for c in cases:
            src = self._source(c)
            use = np.isfinite(c.measured) & np.isfinite(c.predicted) & np.isfinite(src)
            rr, qq = (c.measured - c.predicted)[use], src[use]
            r.append(rr)
            q.append(qq)
            r_mean.append(rr.mean())
            q_mean.append(qq.mean())
            r_fl.append(rr - rr.mean())
            q_fl.append(qq - qq.mean())
            lab.append(c.labels[use].astype(str) if c.labels is not None else np.full(rr.size, ""))
        if not r or sum(x.size for x in r) < 3:
            raise ValueError("too few samples to fit")
        r, q, lab = np.concatenate(r), np.concatenate(q), np.concatenate(lab)
        k, se = _scale(r, q)
        out = {"coefficient": k, "coefficient_se": se,
               "coefficient[static]": _scale(np.asarray(r_mean), np.asarray(q_mean))[0],
               "coefficient[fluctuation]": _scale(np.concatenate(r_fl), np.concatenate(q_fl))[0]}
        for name in sorted(set(lab) - {""}):
            inside = lab == name
            if inside.sum() >= self.min_samples and np.any(q[inside] != 0):
                out[f"coefficient[{name}]"] = _scale(r[inside], q[inside])[0]
        return out

    def apply(self, case, params):
        return case.predicted + params["coefficient"] * self._source(case)

    def reach(self, cases, params):
        return [{"coefficient": k} for k in (-self.max_coefficient, self.max_coefficient)]

    def check(self, cases, params):
        k = params["coefficient"]
        if abs(k) > self.max_coefficient:
            return f"|coefficient| {abs(k):.3g} over {self.max_coefficient:g}: not a transducer leak"
        off = {n: params[n] for n in ("coefficient[static]", "coefficient[fluctuation]")
               if not _within_factor(params[n], k, self.ratio)}
        if off:
            return (f"the leak differs between the static and dynamic load "
                    f"({', '.join(f'{n} {v:.3g}' for n, v in off.items())} against {k:.3g})")
        off = {n: v for n, v in params.items() if n.startswith("coefficient[") and n not in
               ("coefficient[static]", "coefficient[fluctuation]") and not _within_factor(v, k, self.ratio)}
        if off:
            return (f"the leak differs between segments ({', '.join(f'{n} {v:.3g}' for n, v in off.items())} "
                    f"against {k:.3g}): not a transducer leak")
        return None


def _shift(y: np.ndarray, samples: float) -> np.ndarray:
    """``y`` delayed by a (fractional) number of samples, linear interpolation, NaN outside.

    A NaN sample spreads to its neighbours (``np.interp`` propagates it), so
    no value is invented across a gap.
    """
    n = np.arange(y.size, dtype=np.float64)
    return np.interp(n - samples, n, y, left=np.nan, right=np.nan)


class TimeLag(Candidate):
    """The measurement lags the load by a constant time (sensor filter or DAQ delay).

    Constant in time at every speed, which tells it from a tyre relaxation
    length (constant in distance).
    """

    name = "sensor_lag"
    signature = "cross-correlation peak at a positive lag, the same in seconds at every speed"

    def __init__(self, max_lag_s: float = 0.05):
        self.max_lag_s = float(max_lag_s)

    def fit(self, cases):
        lags = []
        for c in cases:
            if c.time_step_s is None:
                raise ValueError(f"case {c.case_id} has no time step: a time lag cannot be fitted")
            r = signatures.lag_by_xcorr(c.measured, c.predicted, c.time_step_s, self.max_lag_s)
            lags.append(r["lag"])
        lags = np.asarray(lags)
        se = float(lags.std(ddof=1) / math.sqrt(lags.size)) if lags.size > 1 else float("nan")
        return {"lag_s": float(lags.mean()), "lag_s_se": se}

    def apply(self, case, params):
        return _shift(case.predicted, params["lag_s"] / case.time_step_s)


class SegmentScale(Candidate):
    """The prediction is off by a factor inside one segment (a friction change on the ramp plate)."""

    signature = "residual confined to one segment, proportional to the prediction there, repeatable"

    def __init__(self, region: str):
        self.region = region
        self.name = f"segment_scale[{region}]"

    def fit(self, cases):
        g, se = _scale(*_pooled(cases, self.region))
        return {"scale": g, "scale_se": se}

    def apply(self, case, params):
        out = case.predicted.copy()
        if case.labels is not None:
            inside = case.labels == self.region
            out[inside] = params["scale"] * case.predicted[inside]
        return out


@dataclasses.dataclass
class Verdict:
    """A candidate's score in one round of :func:`diagnose`."""

    name: str
    params: dict
    mean_gain_pct: float
    gain_se_pct: float
    error_before_pct: float
    error_after_pct: float
    region_error_before_pct: float | None
    region_error_after_pct: float | None
    passed: bool
    reason: str
    #: Largest change of the mean held-out error any parameter set at the edges of the credible range
    #: makes, points (None: not assessed), and whether it exceeds the smallest gain worth a claim.
    reach_pct: float | None = None
    observable: bool | None = None

    def as_dict(self) -> dict:
        return dataclasses.asdict(self)


def heldout_errors(cases: Sequence[Case], predictions: Sequence[np.ndarray], region: str | None = None) -> np.ndarray:
    """Eq. 22 error of each case's prediction (optionally only inside ``region``), %."""
    out = []
    for c, p in zip(cases, predictions):
        use = np.isfinite(c.measured) & np.isfinite(p)
        if region is not None:
            if c.labels is None:
                out.append(np.nan)
                continue
            use &= c.labels == region
        out.append(percentage_error(c.measured[use], p[use]) if use.sum() >= 3 else np.nan)
    return np.asarray(out)


def _score(cand: Candidate, train, held, before, z, min_gain_pct) -> Verdict:
    """``before``: the held-out errors of the current predictions (the same for every candidate of a round)."""
    try:
        params = cand.fit(train)
        after = [cand.apply(c, params) for c in held]
    except ValueError as err:
        return Verdict(cand.name, {}, float("nan"), float("nan"), float("nan"), float("nan"), None, None, False,
                       f"not fitted: {err}")
    implausible = cand.check(train, params)
    after_e = heldout_errors(held, after)
    gains = before - after_e
    ok = np.isfinite(gains)
    if ok.sum() < 2:
        return Verdict(cand.name, params, float("nan"), float("nan"), float(np.nanmean(before)),
                       float(np.nanmean(after_e)), None, None, False, "fewer than two held-out cases to judge on")
    mean = float(gains[ok].mean())
    se = float(gains[ok].std(ddof=1) / math.sqrt(ok.sum()))
    rb = ra = None
    if cand.region is not None:
        rb = float(np.nanmean(heldout_errors(held, [c.predicted for c in held], cand.region)))
        ra = float(np.nanmean(heldout_errors(held, after, cand.region)))
    significant = mean > min_gain_pct and mean > z * se
    passed = significant and implausible is None
    reach_pct = _reach(cand, train, params, held, before)
    if implausible is None and (reach_pct is not None or mean > min_gain_pct):
        # What a credible fit gained is within reach too: a cause that gains is observable. (An
        # unphysical fit's gain is not: a friction coefficient of -7 is outside the range the
        # reach is about.)
        reach_pct = max(reach_pct or 0.0, abs(mean))
    observable = None if reach_pct is None else bool(reach_pct > min_gain_pct)
    reason = (f"held-out gain {mean:.3g} +- {se:.2g} points" +
              ("" if significant else f" (needs > {min_gain_pct:g} and > {z:g} standard errors)") +
              ("" if implausible is None else f"; rejected: {implausible}") +
              ("" if observable is not False else
               f"; not observable in these runs: across its credible range it moves the held-out error by at most "
               f"{reach_pct:.2g} points"))
    return Verdict(cand.name, params, mean, se, float(np.nanmean(before)), float(np.nanmean(after_e)), rb, ra,
                   passed, reason, reach_pct, observable)


def _reach(cand: Candidate, train, params, held, before) -> float | None:
    """The largest mean |change| of the held-out errors over ``cand.reach`` (see :meth:`Candidate.reach`)."""
    try:
        probes = cand.reach(train, params)
    except ValueError:
        return None
    changes = []
    for params in probes or []:
        try:
            after = heldout_errors(held, [cand.apply(c, params) for c in held])
        except ValueError:
            continue  # this edge cannot be evaluated (an estimate's table does not reach it)
        d = np.abs(after - before)
        if np.isfinite(d).any():
            changes.append(float(np.nanmean(d)))
    return max(changes) if changes else None


def diagnose(cases: Sequence[Case], candidates: Sequence[Candidate], baseline: Candidate, *,
             z: float = DEFAULT_Z, min_gain_pct: float = DEFAULT_MIN_GAIN_PCT, max_causes: int = 5,
             return_cases: bool = False):
    """Greedy search for named causes that gain on held-out cases (see the module notes).

    Parameters
    ----------
    cases : sequence of Case
        Training and held-out cases (at least two held out).
    candidates : sequence of Candidate
        Named causes; each accepted one is removed from later rounds.
    z, min_gain_pct : float
        Pass criteria of a held-out gain.
    baseline : Candidate
        The mis-calibration re-fit a named cause must beat
        (:class:`LinearisedRefit` of the model's parameters, or
        :class:`Recalibration`, which also absorbs a pure sensor gain).
    max_causes : int
    return_cases : bool
        Also return the cases with every accepted cause applied.

    Returns
    -------
    dict (and, with ``return_cases``, the list of final cases)
        ``accepted`` (list of verdict dicts in acceptance order, each with its
        round), ``rounds`` (every verdict of every round, baseline included),
        ``error_before_pct`` and ``error_after_pct`` (held-out means),
        ``whiteness`` of the final held-out residuals (``white``,
        ``fraction_outside`` of the worst case) and ``residual_by_segment``
        (rms of the pooled held-out residual per segment label, ``before``
        and ``after``).
    """
    cases = list(cases)
    if sum(not c.training for c in cases) < 2 or not any(c.training for c in cases):
        raise ValueError("diagnose needs training cases and at least two held-out cases")
    pool = list(candidates)
    current = cases
    accepted, rounds = [], []
    start = float(np.nanmean(heldout_errors([c for c in cases if not c.training],
                                            [c.predicted for c in cases if not c.training])))
    baseline_used = False
    for k in range(max_causes):
        train = [c for c in current if c.training]
        held = [c for c in current if not c.training]
        before = heldout_errors(held, [c.predicted for c in held])
        base = _score(baseline, train, held, before, z, min_gain_pct)
        if baseline_used:
            base.passed, base.reason = False, "already applied"
        bar_only = base.passed and not baseline.acceptable
        if bar_only:
            base.reason += "; scored as the bar only, not a finding on this channel"
        verdicts = [_score(c, train, held, before, z, min_gain_pct) for c in pool]
        round_record = [dict(base.as_dict(), round=k, baseline=True)]
        best, best_cand = None, None
        for cand, v in zip(pool, verdicts):
            if v.passed and base.passed and not (v.mean_gain_pct > base.mean_gain_pct):
                v.passed = False
                v.reason += f"; does not beat the baseline re-fit ({base.mean_gain_pct:.3g} points)"
            round_record.append(dict(v.as_dict(), round=k, baseline=False))
            if v.passed and (best is None or v.mean_gain_pct > best.mean_gain_pct):
                best, best_cand = v, cand
        rounds += round_record
        if not bar_only and base.passed and (best is None or base.mean_gain_pct >= best.mean_gain_pct):
            # Re-tuning the model's own parameters explains the residual best: mis-calibration.
            best, best_cand = base, baseline
        if best is None:
            break
        updated = [best_cand.update(c, best.params) for c in current]
        accepted.append(dict(best.as_dict(), round=k, signature=best_cand.signature, region=best_cand.region,
                             evidence=cause_evidence(current, updated)))
        current = updated
        if best_cand is baseline:
            baseline_used = True
        else:
            pool.remove(best_cand)
    held = [c for c in current if not c.training]
    end = float(np.nanmean(heldout_errors(held, [c.predicted for c in held])))
    white = []
    for c in held:
        r = c.measured - c.predicted
        try:
            white.append(signatures.whiteness(r))
        except ValueError:
            continue
    worst = max((w["fraction_outside"] for w in white), default=float("nan"))
    result = {"accepted": accepted, "rounds": rounds, "error_before_pct": start, "error_after_pct": end,
              "whiteness": {"white": bool(white) and all(w["white"] for w in white), "fraction_outside": worst},
              "residual_by_segment": {"before": _segment_rms([c for c in cases if not c.training]),
                                      "after": _segment_rms(held)}}
    return (result, current) if return_cases else result


#: Most samples an accepted cause's evidence keeps (a figure's worth, not the whole run).
EVIDENCE_SAMPLES = 800


def cause_evidence(before: Sequence[Case], after: Sequence[Case], max_samples: int = EVIDENCE_SAMPLES) -> dict:
    """What an accepted cause explains, on the held-out case it helped most: the residual it met
    and the change of the prediction it made, on the case's axis (``meta['distance_m']`` or
    ``meta['x_m']``, else the sample index), at most ``max_samples`` evenly strided samples."""
    pairs = [(b, a) for b, a in zip(before, after) if not b.training]
    if not pairs:
        return {}
    gains = [b.error_pct() - a.error_pct() for b, a in pairs]
    k = int(np.nanargmax(np.where(np.isfinite(gains), gains, -np.inf)))
    b, a = pairs[k]
    for name in ("distance_m", "x_m"):
        axis = b.meta.get(name)
        if axis is not None and np.shape(axis) == b.measured.shape:
            break
    else:
        name, axis = "sample", np.arange(b.measured.size, dtype=float)
    stride = max(1, math.ceil(b.measured.size / max_samples))
    sl = slice(None, None, stride)
    return {"case": b.case_id, "axis": name, "x": np.asarray(axis, dtype=float)[sl].tolist(),
            "residual_before": (b.measured - b.predicted)[sl].tolist(),
            "explained": (a.predicted - b.predicted)[sl].tolist(),
            "labels": None if b.labels is None else [str(v) for v in np.asarray(b.labels)[sl]],
            "error_before_pct": b.error_pct(), "error_after_pct": a.error_pct()}


def _segment_rms(cases: Sequence[Case]) -> dict:
    """Rms residual of the pooled cases per segment label (evidence of where a cause acts)."""
    if not cases or any(c.labels is None for c in cases):
        return {}
    r = np.concatenate([c.measured - c.predicted for c in cases])
    lab = np.concatenate([np.asarray(c.labels, dtype=object) for c in cases])
    use = np.isfinite(r)
    return {str(name) or "outside": float(np.sqrt(np.mean(r[use & (lab == name)] ** 2)))
            for name in dict.fromkeys(lab[use].tolist())}
