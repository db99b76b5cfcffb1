"""The diagnosis engine on synthetic records with one hidden cause each (and none, and two).

A prediction is band-limited noise (a force on a distance axis, 1 mm steps);
the "measurement" is the prediction with a hidden effect applied, plus white
sensor noise. Three speeds x two repeats: repeat 1 at two speeds trains, the
rest is held out. The engine must name the hidden effect first, recover its
main parameter within 25 % and lower the held-out error, claim nothing on
noise alone, and prefer the baseline re-fit when the "effect" is a
mis-calibration of the model's own parameter.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from roadtex.diagnosis import signatures as sig
from roadtex.diagnosis.engine import (
    Case,
    Gain,
    LinearisedRefit,
    SegmentScale,
    TimeLag,
    diagnose,
)

N = 4000
STEP_M = 1e-3
SPEEDS_KMH = (5.0, 10.0, 15.0)
NOISE_FRACTION = 0.02


def band_limited(rng, n=N, width=25):
    kernel = np.hanning(width)
    return 1000.0 * np.convolve(rng.standard_normal(n + width), kernel / kernel.sum(), mode="same")[:n]


def shifted(y, samples):
    n = np.arange(y.size, dtype=float)
    return np.interp(n - samples, n, y)


def labels(n=N):
    lab = np.full(n, "paving", dtype=object)
    lab[n // 3: 2 * n // 3] = "ramp"
    return lab


def sensitivity(pred):
    # what a 10 % stiffer tyre would change: the short-wavelength content
    return np.convolve(pred, np.ones(15) / 15, mode="same") - pred


def make_cases(effect, seed=1):
    rng = np.random.default_rng(seed)
    cases = []
    for i, v in enumerate(SPEEDS_KMH):
        dt = STEP_M / (v / 3.6)
        for repeat in (1, 2):
            pred = band_limited(rng)
            truth = effect(pred, dt)
            meas = truth + NOISE_FRACTION * pred.std() * rng.standard_normal(N)
            cases.append(Case(f"v{v:g}_r{repeat}", training=(repeat == 1 and i < 2), step=STEP_M,
                              measured=meas, predicted=pred, time_step_s=dt, labels=labels(),
                              meta={"sensitivities": {"stiffness": sensitivity(pred)}}))
    return cases


CANDIDATES = (Gain(), TimeLag(max_lag_s=0.05), SegmentScale("ramp"), SegmentScale("paving"))
BASELINE = LinearisedRefit(["stiffness"])


def run(effect, seed=1):
    return diagnose(make_cases(effect, seed), CANDIDATES, BASELINE)


# ---------------------------------------------------------------------------
# signatures
# ---------------------------------------------------------------------------


def test_whiteness_separates_white_noise_from_a_correlated_residual():
    rng = np.random.default_rng(0)
    white = rng.standard_normal(5000)
    assert sig.whiteness(white)["white"]
    ar = np.zeros(5000)
    for k in range(1, ar.size):
        ar[k] = 0.9 * ar[k - 1] + white[k]
    w = sig.whiteness(ar)
    assert not w["white"] and w["acf"][0] == pytest.approx(0.9, abs=0.03)
    with pytest.raises(ValueError):
        sig.whiteness(np.zeros(500))


def test_lag_by_xcorr_recovers_a_fractional_delay():
    y = band_limited(np.random.default_rng(2))
    r = sig.lag_by_xcorr(shifted(y, 7.4), y, step=0.5e-3, max_lag=0.02)
    assert r["lag"] == pytest.approx(7.4 * 0.5e-3, rel=0.03) and r["peak"] > 0.99 and not r["at_limit"]
    assert sig.lag_by_xcorr(shifted(y, -3.0), y, 1.0, 10.0)["lag"] == pytest.approx(-3.0, abs=0.1)


def test_gain_offset_segments_and_orders():
    rng = np.random.default_rng(3)
    p = rng.standard_normal(1000)
    g = sig.gain_and_offset(1.07 * p + 2.0, p)
    assert g["gain"] == pytest.approx(1.07, abs=1e-12) and g["offset"] == pytest.approx(2.0, abs=1e-12)
    r = np.where(labels(1000) == "ramp", 3.0, 1.0) * rng.standard_normal(1000)
    e = sig.segment_energy(r, labels(1000))
    assert e["ramp"]["ratio"] > 2 and e["paving"]["ratio"] < 0.5
    assert e["ramp"]["share"] + e["paving"]["share"] == pytest.approx(1.0)
    theta = np.linspace(0, 40 * np.pi, 4000)
    o = sig.order_spectrum(0.3 * np.cos(theta + 0.5) + 0.1 * np.cos(2 * theta - 1.0) + 0.01 * rng.standard_normal(4000),
                           theta)
    assert o[1]["amplitude"] == pytest.approx(0.3, rel=0.02) and o[1]["phase_rad"] == pytest.approx(0.5, abs=0.02)
    assert o[2]["amplitude"] == pytest.approx(0.1, rel=0.05) and o[2]["phase_rad"] == pytest.approx(-1.0, abs=0.05)
    assert o[3]["amplitude"] < 0.005


# ---------------------------------------------------------------------------
# hidden effects
# ---------------------------------------------------------------------------


@pytest.mark.parametrize("seed", [11, 12, 13])
def test_hidden_sensor_lag_is_named_and_recovered(seed):
    lag_s = np.random.default_rng(seed).uniform(0.003, 0.012)
    out = run(lambda p, dt: shifted(p, lag_s / dt), seed)
    first = out["accepted"][0]
    assert first["name"] == "sensor_lag"
    assert first["params"]["lag_s"] == pytest.approx(lag_s, rel=0.25)
    assert out["error_after_pct"] < out["error_before_pct"]


@pytest.mark.parametrize("seed", [21, 22])
def test_hidden_sensor_gain_is_named_and_recovered(seed):
    gain = 1.0 + np.random.default_rng(seed).uniform(0.03, 0.08)
    out = run(lambda p, dt: gain * p, seed)
    first = out["accepted"][0]
    assert first["name"] == "sensor_gain"
    assert first["params"]["gain"] - 1 == pytest.approx(gain - 1, rel=0.25)
    assert out["error_after_pct"] < out["error_before_pct"]


def test_hidden_segment_friction_change_is_localised():
    out = run(lambda p, dt: np.where(labels() == "ramp", 0.85, 1.0) * p, 31)
    first = out["accepted"][0]
    assert first["name"] == "segment_scale[ramp]"
    assert first["params"]["scale"] - 1 == pytest.approx(-0.15, rel=0.25)
    assert first["region_error_after_pct"] < first["region_error_before_pct"]


def test_noise_alone_claims_nothing():
    for seed in (41, 42, 43):
        out = run(lambda p, dt: p, seed)
        assert out["accepted"] == [], out["accepted"]
        assert out["whiteness"]["white"]


def test_two_effects_are_both_found():
    lag_s = 0.008
    out = run(lambda p, dt: np.where(labels() == "ramp", 0.85, 1.0) * shifted(p, lag_s / dt), 51)
    names = [a["name"] for a in out["accepted"]]
    assert {"sensor_lag", "segment_scale[ramp]"} <= set(names[:3]), names
    lag = next(a for a in out["accepted"] if a["name"] == "sensor_lag")
    assert lag["params"]["lag_s"] == pytest.approx(lag_s, rel=0.25)


def test_mis_calibration_is_not_mistaken_for_a_named_cause():
    out = run(lambda p, dt: p + 0.6 * sensitivity(p), 61)
    assert out["accepted"] and out["accepted"][0]["name"] == "baseline_refit"
    assert out["accepted"][0]["params"]["stiffness"] == pytest.approx(0.6, rel=0.25)
    assert all(a["name"] == "baseline_refit" for a in out["accepted"])


def test_diagnose_needs_held_out_cases():
    cases = make_cases(lambda p, dt: p)
    for c in cases:
        c.training = True
    with pytest.raises(ValueError, match="held-out"):
        diagnose(cases, CANDIDATES, BASELINE)
    assert math.isfinite(cases[0].error_pct())


def test_a_baseline_that_only_bars_is_never_accepted_but_still_bars():
    # The re-fit explains the residual (a mis-calibration); marked bar-only it is not a finding, and the
    # weaker named causes it beats stay rejected.
    base = LinearisedRefit(["stiffness"])
    base.acceptable = False
    out = diagnose(make_cases(lambda p, dt: p + 0.6 * sensitivity(p), 61), CANDIDATES, base)
    assert out["accepted"] == []
    first = [v for v in out["rounds"] if v["round"] == 0]
    assert first[0]["baseline"] and first[0]["passed"] and "bar only" in first[0]["reason"]
    assert all(not v["passed"] for v in first[1:])


def test_a_fixed_candidate_is_judged_with_the_parameters_fitted_elsewhere():
    from roadtex.diagnosis.engine import Fixed
    gain = 1.05
    cases = make_cases(lambda p, dt: gain * p, 71)
    right = diagnose(cases, [Fixed(Gain(), {"gain": gain, "gain_se": 0.0}, "fitted elsewhere")], BASELINE)
    assert right["accepted"][0]["name"] == "sensor_gain" and right["accepted"][0]["params"]["gain"] == gain
    # The same candidate with the wrong parameters does not gain: it is not re-fitted to the data (what
    # the gain leaves is then the re-fit's).
    wrong = diagnose(cases, [Fixed(Gain(), {"gain": 0.95, "gain_se": 0.0}, "fitted elsewhere")], BASELINE)
    assert all(a["name"] == "baseline_refit" for a in wrong["accepted"])
    verdict = next(v for v in wrong["rounds"] if v["name"] == "sensor_gain")
    assert verdict["mean_gain_pct"] < 0 and verdict["params"]["gain"] == 0.95


def test_scale_standard_error_holds_for_a_correlated_residual():
    # For m = g p + e with AR(1) noise e (rho 0.9), the textbook standard error of g is about
    # sqrt((1 - rho) / (1 + rho)) = 0.23 of the true spread; the inflated one must match the spread
    # of g over many records.
    from roadtex.diagnosis.engine import _scale
    rng = np.random.default_rng(5)
    rho, n = 0.9, 2000
    p = band_limited(rng, n=n, width=5)
    fits = []
    for _ in range(300):
        w = rng.standard_normal(n)
        e = np.empty(n)
        e[0] = w[0]
        for i in range(1, n):
            e[i] = rho * e[i - 1] + math.sqrt(1 - rho * rho) * w[i]
        fits.append(_scale(1.05 * p + 50.0 * e, p))
    g = np.array([f[0] for f in fits])
    se = np.array([f[1] for f in fits])
    assert g.mean() == pytest.approx(1.05, abs=3 * g.std() / math.sqrt(g.size))
    assert np.median(se) == pytest.approx(g.std(), rel=0.2)


# ---------------------------------------------------------------------------
# observability: what a cause could change at the edges of its credible range
# ---------------------------------------------------------------------------


class _Named(LinearisedRefit):
    def __init__(self, name, parameter, bounds=None):
        super().__init__([parameter], None if bounds is None else {parameter: bounds})
        self.name = name


def test_a_cause_the_runs_cannot_show_is_reported_not_observable():
    cases = make_cases(lambda p, dt: p)
    for c in cases:
        s = c.meta["sensitivities"]["stiffness"]
        c.meta["sensitivities"].update(faint=1e-5 * s, strong=s)
    out = diagnose(cases, [_Named("faint", "faint", (-1.0, 1.0)), _Named("strong", "strong", (-1.0, 1.0)),
                           _Named("unbounded", "strong")], BASELINE)
    v = {r["name"]: r for r in out["rounds"] if not r["baseline"]}
    assert v["faint"]["observable"] is False and v["faint"]["reach_pct"] < 0.01
    assert "not observable in these runs" in v["faint"]["reason"]
    # a short-wave sensitivity as large as the load's own short waves moves the error by points
    assert v["strong"]["observable"] is True and v["strong"]["reach_pct"] > 1.0
    assert "not observable" not in v["strong"]["reason"]
    assert v["unbounded"]["reach_pct"] is None and v["unbounded"]["observable"] is None
    assert out["accepted"] == []


def test_a_cause_that_gains_is_observable_whatever_its_range():
    out = run(lambda p, dt: 1.08 * p)
    gain = next(r for r in out["rounds"] if r["name"] == "sensor_gain" and r["round"] == 0)
    assert gain["passed"] and gain["observable"] is True
    assert gain["reach_pct"] >= gain["mean_gain_pct"] > 0.2


def test_an_unphysical_fit_s_gain_does_not_make_a_cause_observable():
    cases = make_cases(lambda p, dt: p + 0.3 * sensitivity(p))
    for c in cases:
        c.meta["sensitivities"]["faint"] = 1e-3 * c.meta["sensitivities"]["stiffness"]
    # the residual needs the faint sensitivity 300 times over: a gain, from a coefficient far outside its range
    out = diagnose(cases, [_Named("faint", "faint", (-1.0, 1.0))], LinearisedRefit(["stiffness"], {"stiffness": (-0.01, 0.01)}))
    v = next(r for r in out["rounds"] if r["name"] == "faint" and r["round"] == 0)
    assert v["mean_gain_pct"] > 0.2 and "unphysical" in v["reason"]
    assert v["observable"] is False and v["reach_pct"] < 0.2


def test_parabola_vertex_of_three_points():
    x = np.array([0.5, 1.0, 2.0])
    vertex, a = sig.parabola_vertex(x, 3.0 * (x - 1.3) ** 2 + 0.7)
    assert vertex == pytest.approx(1.3, abs=1e-12) and a == pytest.approx(3.0, rel=1e-12)
    vertex, a = sig.parabola_vertex(x, -(x - 0.9) ** 2)
    assert vertex == pytest.approx(0.9, abs=1e-12) and a < 0
    # kept within the points, and a straight line has no vertex
    assert sig.parabola_vertex(x, (x - 5.0) ** 2)[0] == 2.0
    assert sig.parabola_vertex(x, 2 * x) == (1.0, 0.0)
    with pytest.raises(ValueError, match="increasing"):
        sig.parabola_vertex([1.0, 1.0, 2.0], [0.0, 1.0, 2.0])
