"""The macro diagnosis: model extensions, measured-world ramp effects, cases from runs and the candidates.

The end-to-end runs over simulated trailers are the workflow's (results/diagnosis/macro.json);
here the runs are synthetic series whose sensitivities are known, so every
verdict has an exact expectation.
"""

import dataclasses
import json
import math

import numpy as np
import pandas as pd
import pytest

from roadtex.diagnosis.macro import (
    apply_sensor_gains,
    macro_candidates,
    read_report,
    report_json,
    run_macro_diagnosis,
    sensitivity_runs,
    skid_plan_problem,
)
from roadtex.errors import InputError
from roadtex.surface.grid import RoadGrid
from roadtex.tables.diagnosis_tables import macro_table
from roadtex.vehicle.extension import ModelExtension, harmonic_profile, mu_sections

SEGMENTS = [
    {"name": "approach", "surface": "floor", "x_start_m": 0.0, "x_end_m": 0.3},
    {"name": "on_ramp", "surface": "ramp_plate", "x_start_m": 0.3, "x_end_m": 0.7},
    {"name": "block", "surface": "granite_paving_replica", "x_start_m": 0.7, "x_end_m": 1.7},
    {"name": "off_ramp", "surface": "ramp_plate", "x_start_m": 1.7, "x_end_m": 2.1},
    {"name": "exit", "surface": "floor", "x_start_m": 2.1, "x_end_m": 2.4},
]
CFG = {"tyre_sensitivities": {"vertical_stiffness_N_per_m": 1.1}, "tyre_factor_range": [0.5, 2.0],
       "friction_surfaces": ["ramp_plate"], "friction_probe_mu": 0.5, "friction_mu_range": [0.05, 2.0],
       "profile_surfaces": ["ramp_plate"], "profile_terms": 3, "profile_probe_mm": 1.0,
       "profile_max_amplitude_mm": 20.0, "training_repeats": 2,
       "channels": ["fz_N", "fy_N"], "profile_channel": "fz_N", "gain_segment_ratio": 2.0,
       "crosstalk_sources": ["fx_N", "fy_N", "fz_N"], "crosstalk_max": 0.1}
COMP = {"step_mm": 1.0, "max_shift_mm": 100, "exclude_start_m": 0.25}


# ----------------------------------------------------------------------------- extensions

def test_harmonic_profile_vanishes_at_the_segment_ends_and_has_the_series_rms():
    x = np.linspace(0.0, 1.0, 200001)
    a = [0.002, -0.001, 0.0005]
    z = harmonic_profile(x, 0.2, 0.6, a)
    assert z[x < 0.2].max() == 0 and z[x >= 0.6].max() == 0
    assert abs(harmonic_profile(np.array([0.2 + 1e-9, 0.6 - 1e-9]), 0.2, 0.6, a)).max() < 1e-10
    inside = (x >= 0.2) & (x < 0.6)
    # Half-sines are orthogonal on the segment: rms = sqrt(sum a_k^2 / 2).
    assert math.isclose(np.sqrt(np.mean(z[inside] ** 2)), math.sqrt(sum(v * v for v in a) / 2), rel_tol=1e-4)


def test_extension_edits_the_grid_friction_and_tyre_and_validates():
    grid = RoadGrid(np.zeros((2401, 3)), 1e-3, 0.1, 0.0, -0.1)
    ext = ModelExtension.from_dict({"segment_harmonics": {"on_ramp": [0.001]}, "surface_mu": {"ramp_plate": 0.4},
                                    "tyre_factors": {"vertical_stiffness_N_per_m": 1.2}})
    z = ext.grid(grid, SEGMENTS).z
    assert math.isclose(z[500, 0], 0.001, rel_tol=1e-9) and np.all(z[500] == z[500, 0]) and z[1000, 1] == 0
    assert ext.mu(SEGMENTS, 1.0) == [(0.0, 1.0), (0.3, 0.4), (0.7, 1.0), (1.7, 0.4), (2.1, 1.0)]
    assert mu_sections(SEGMENTS, {"floor": 0.8}, 1.0) == [(0.0, 0.8), (0.3, 1.0), (2.1, 0.8), (2.4, 1.0)]
    from roadtex.vehicle.tyre import TyreParams
    p = TyreParams()
    assert math.isclose(ext.tyre(p).vertical_stiffness_N_per_m, 1.2 * p.vertical_stiffness_N_per_m)
    assert ModelExtension.from_dict(None).empty
    for bad, msg in (({"tyre": {}}, "unknown keys"), ({"tyre_factors": {"stiffness": 1.1}}, "not a tyre parameter"),
                     ({"tyre_factors": {"vertical_stiffness_N_per_m": -1}}, "factor > 0"),
                     ({"surface_mu": {"ramp_plate": float("nan")}}, "mu >= 0"),
                     ({"segment_harmonics": {"on_ramp": [0.2]}}, "under 0.05 m")):
        with pytest.raises(ValueError, match=msg):
            ModelExtension.from_dict(bad)
    with pytest.raises(ValueError, match="no segment 'ramp'"):
        ModelExtension.from_dict({"segment_harmonics": {"ramp": [0.001]}}).grid(grid, SEGMENTS)
    with pytest.raises(ValueError, match="not in the section"):
        ModelExtension.from_dict({"surface_mu": {"ice": 0.1}}).mu(SEGMENTS, 1.0)


def test_sensitivity_runs_are_named_for_what_they_perturb():
    runs = sensitivity_runs(CFG, SEGMENTS)
    assert sorted(runs) == sorted(["tyre-vertical_stiffness_N_per_m", "mu-ramp_plate"] +
                                  [f"h-{s}-{k}" for s in ("on_ramp", "off_ramp") for k in (1, 2, 3)])
    assert runs["h-off_ramp-2"] == {"segment_harmonics": {"off_ramp": [0.0, 0.001, 0.0]}}
    with pytest.raises(ValueError, match="'ice' is not a surface"):
        sensitivity_runs({**CFG, "friction_surfaces": ["ice"]}, SEGMENTS)


# ----------------------------------------------------------------------------- measured-world effects

def test_ramp_unevenness_is_the_same_physical_ramp_in_every_repeat():
    from roadtex.site.instruments.trailer_runs import ramp_unevenness_profile
    x = np.arange(0.0, 2.4, 1e-4)
    ramps = [(0.3, 0.7), (1.7, 2.1)]
    dz = ramp_unevenness_profile(x, ramps, 1.5e-3, (0.12, 0.5), seed=7)
    for x0, x1 in ramps:
        inside = (x >= x0) & (x < x1)
        assert math.isclose(np.sqrt(np.mean(dz[inside] ** 2)), 1.5e-3, rel_tol=0.01)
    assert np.all(dz[(x < 0.3) | ((x >= 0.7) & (x < 1.7)) | (x >= 2.1)] == 0)
    np.testing.assert_array_equal(dz, ramp_unevenness_profile(x, ramps, 1.5e-3, (0.12, 0.5), seed=7))
    assert not np.allclose(dz, ramp_unevenness_profile(x, ramps, 1.5e-3, (0.12, 0.5), seed=8))


# ----------------------------------------------------------------------------- synthetic runs

def _smooth(rng, x, scale, corr_m=0.05):
    n = x.size
    w = rng.standard_normal(n)
    k = np.exp(-0.5 * (np.arange(-int(3 * corr_m / 1e-3), int(3 * corr_m / 1e-3) + 1) * 1e-3 / corr_m) ** 2)
    out = np.convolve(w, k / np.sqrt((k * k).sum()), mode="same")
    return scale * out


def _world(seed=0):
    """Baseline, sensitivity runs (known responses) and a measured-run factory."""
    rng = np.random.default_rng(seed)
    x = np.arange(-0.5, 2.4, 1e-3)
    labels = {s["name"]: (x >= s["x_start_m"]) & (x < s["x_end_m"]) for s in SEGMENTS}
    fz = 3900 + _smooth(rng, x, 250.0)
    fy = 100 + _smooth(rng, x, 60.0)
    sens = {"tyre-vertical_stiffness_N_per_m": {"fz_N": 0.08 * (fz - 3900), "fy_N": 0.02 * (fy - 100)}}
    ramp = labels["on_ramp"] | labels["off_ramp"]
    sens["mu-ramp_plate"] = {"fz_N": np.zeros_like(x), "fy_N": np.where(ramp, -25.0, 0.0)}
    for seg in ("on_ramp", "off_ramp"):
        s = next(s for s in SEGMENTS if s["name"] == seg)
        for k in (1, 2, 3):
            shape = harmonic_profile(x, s["x_start_m"], s["x_end_m"], [0.0] * (k - 1) + [1.0])
            sens[f"h-{seg}-{k}"] = {"fz_N": 180.0 * shape, "fy_N": 8.0 * shape}
    base = {"fz_N": fz, "fy_N": fy}

    def series(chans, dx=0.0):
        d = {"distance_m": x + dx}
        for ch in ("fx_N", "fz_N", "fy_N", "mx_N_m", "my_N_m", "mz_N_m"):
            d[f"left_{ch}"] = chans.get(ch, np.zeros_like(x))
        return pd.DataFrame(d)

    baseline = (series(base), {"measured_wheel": "left", "segments": SEGMENTS, "speed_kmh": 5.0})
    sensitivities = {n: series({ch: base[ch] + v[ch] for ch in base}) for n, v in sens.items()}

    def measured(effects: dict, n=4, noise_N=5.0, gains=None, leaks=None):
        out = []
        for r in range(1, n + 1):
            chans = {ch: base[ch] + sum(a * sens[name][ch] for name, a in effects.items()) for ch in base}
            for ch, g in (gains or {}).items():
                chans[ch] = g(x) * chans[ch]
            for target, (source, k) in (leaks or {}).items():
                chans[target] = chans[target] + k * chans[source]
            chans = {ch: v + noise_N * rng.standard_normal(x.size) for ch, v in chans.items()}
            # The light gate's start error: the log's distances are off by up to 2 cm.
            shift = rng.uniform(-0.02, 0.02)
            out.append((series(chans, dx=shift),
                        {"measured_wheel": "left", "speed_kmh": 5.0, "repeat": r, "measurement": f"wft_r{r}"}))
        return out

    return baseline, sensitivities, measured


def _diagnose(baseline, sens, measured, cfg=CFG):
    return run_macro_diagnosis(measured, baseline, sens, SEGMENTS, cfg, COMP, z=2.33, min_gain_pct=0.2,
                               max_causes=4)


def test_noise_alone_claims_nothing():
    baseline, sens, measured = _world(1)
    rep = _diagnose(baseline, sens, measured({}))
    for ch, res in rep["channels"].items():
        assert res["accepted"] == [], (ch, res["accepted"])
        # Nothing applied: the held-out error is where it started. (The residual is not white: the logs'
        # noise is interpolated onto the comparison grid, which correlates neighbours.)
        assert res["error_after_pct"] == res["error_before_pct"]
    assert ModelExtension.from_dict(rep["extension"]).empty and rep["sensor_gains"] == {}


def test_a_ramp_profile_is_found_first_with_its_height_and_becomes_the_extension():
    baseline, sens, measured = _world(2)
    a = {"h-on_ramp-1": 1.5, "h-on_ramp-3": -0.8, "h-off_ramp-2": 1.1}
    rep = _diagnose(baseline, sens, measured(a))
    fz = rep["channels"]["fz_N"]
    first = fz["accepted"][0]
    assert first["name"] == "segment_profile[ramp_plate]"
    true_rms = math.sqrt((1.5 ** 2 + 0.8 ** 2 + 1.1 ** 2) / 2 / 2)
    assert abs(first["physical"]["rms_mm"] - true_rms) < 0.25 * true_rms
    assert first["region_error_after_pct"] < first["region_error_before_pct"]
    assert fz["error_after_pct"] < fz["error_before_pct"]
    coeffs = rep["extension"]["segment_harmonics"]
    assert math.isclose(coeffs["on_ramp"][0], 1.5e-3, rel_tol=0.05) and abs(coeffs["off_ramp"][0]) < 1e-4


def test_a_friction_change_is_found_with_its_mu_and_an_unphysical_one_is_rejected():
    baseline, sens, measured = _world(3)
    # a = 0.8 of the probe's change 1 -> 0.5: mu = 0.6 on the ramp plate.
    rep = _diagnose(baseline, sens, measured({"mu-ramp_plate": 0.8}))
    fy = rep["channels"]["fy_N"]
    assert fy["accepted"][0]["name"] == "surface_friction[ramp_plate]"
    assert abs(fy["accepted"][0]["physical"]["mu"] - 0.6) < 0.25 * 0.6
    assert math.isclose(rep["extension"]["surface_mu"]["ramp_plate"], 0.6, rel_tol=0.1)
    # a = -4: mu = 3, which no plate has: the same residual gains but is not a friction change.
    rep = _diagnose(baseline, sens, measured({"mu-ramp_plate": -4.0}))
    verdict = next(v for v in rep["channels"]["fy_N"]["rounds"] if v["name"] == "surface_friction[ramp_plate]")
    assert verdict["mean_gain_pct"] > 1 and not verdict["passed"] and "unphysical" in verdict["reason"]
    assert rep["extension"]["surface_mu"].get("ramp_plate", 1.0) < 2.0


def test_a_sensor_gain_is_found_but_a_gain_confined_to_one_segment_is_not_a_sensor_gain():
    baseline, sens, measured = _world(4)
    rep = _diagnose(baseline, sens, measured({}, gains={"fz_N": lambda x: np.full_like(x, 1.04)}))
    fz = rep["channels"]["fz_N"]
    assert fz["accepted"][0]["name"] == "sensor_gain"
    assert abs(fz["accepted"][0]["physical"]["gain"] - 1.04) < 0.25 * 0.04
    assert rep["sensor_gains"]["fz_N"] == pytest.approx(1.04, abs=0.01)
    rep = _diagnose(baseline, sens, measured({}, gains={"fz_N": lambda x: np.where((x > 0.7) & (x < 1.7), 1.08, 1.0)}))
    verdict = next(v for v in rep["channels"]["fz_N"]["rounds"] if v["name"] == "sensor_gain" and v["round"] == 0)
    assert not verdict["passed"] and "differs between segments" in verdict["reason"]
    assert "fz_N" not in rep["sensor_gains"]


def test_a_tyre_mis_calibration_goes_to_the_baseline_refit():
    baseline, sens, measured = _world(5)
    rep = _diagnose(baseline, sens, measured({"tyre-vertical_stiffness_N_per_m": 2.0}))
    first = rep["channels"]["fz_N"]["accepted"][0]
    assert first["name"] == "baseline_refit"
    # a = 2 of a 10 % probe: the tyre is 20 % stiffer.
    assert abs(first["physical"]["vertical_stiffness_N_per_m"]["factor"] - 1.2) < 0.25 * 0.2
    assert rep["extension"]["tyre_factors"]["vertical_stiffness_N_per_m"] == pytest.approx(1.2, abs=0.02)


def test_the_report_round_trips_as_strict_json_and_tabulates(tmp_path):
    baseline, sens, measured = _world(6)
    rep = _diagnose(baseline, sens, measured({"h-on_ramp-2": 1.0}))
    path = tmp_path / "macro.json"
    path.write_text(report_json(rep))
    back = read_report(path)
    assert back["channels"]["fz_N"]["accepted"][0]["name"] == "segment_profile[ramp_plate]"
    table = macro_table(back)
    assert set(table["channel"]) == {"fz_N", "fy_N"} and table["accepted"].sum() >= 1
    assert {"mean_gain_pct", "gain_se_pct", "heldout_before_pct", "heldout_after_pct", "main_parameter"} <= set(table)
    (tmp_path / "bad.json").write_text(json.dumps({"channels": {}}))
    with pytest.raises(InputError, match="bad.json: extension: missing"):
        read_report(tmp_path / "bad.json")
    (tmp_path / "nan.json").write_text("{")
    with pytest.raises(InputError, match="nan.json"):
        read_report(tmp_path / "nan.json")


def test_too_few_held_out_repeats_is_an_error_and_gains_apply_to_the_measured_wheel():
    baseline, sens, measured = _world(7)
    with pytest.raises(ValueError, match="at least two held-out repeats"):
        _diagnose(baseline, sens, measured({}, n=3))
    s = apply_sensor_gains(baseline[0], "left", {"fz_N": 1.1})
    np.testing.assert_allclose(s["left_fz_N"], 1.1 * baseline[0]["left_fz_N"])
    with pytest.raises(ValueError, match="no column 'right_fz_N'"):
        apply_sensor_gains(baseline[0], "right", {"fz_N": 1.1})
    cands, base = macro_candidates(CFG, SEGMENTS)
    assert [c.name for c in cands] == ["sensor_gain", "crosstalk[fx_N]", "crosstalk[fy_N]", "crosstalk[fz_N]",
                                       "surface_friction[ramp_plate]", "segment_profile[ramp_plate]"]
    assert "crosstalk[fz_N]" not in [c.name for c in macro_candidates(CFG, SEGMENTS, channel="fz_N")[0]]
    assert base.parameters == ["tyre-vertical_stiffness_N_per_m"]


def test_the_evidence_figure_is_drawn(tmp_path):
    from roadtex.report.diagnosis_figures import macro_figure
    baseline, sens, measured = _world(8)
    runs = measured({"h-on_ramp-1": 1.5})
    rep = _diagnose(baseline, sens, runs)
    ext = (sens["h-on_ramp-1"].assign(left_fz_N=lambda d: baseline[0]["left_fz_N"] + 1.5 * (d["left_fz_N"] -
                                                                                               baseline[0]["left_fz_N"])),
           baseline[1])
    path = macro_figure(rep, runs, baseline, ext, COMP, tmp_path / "macro.png")
    assert path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and path.stat().st_size > 20000


def test_a_ramp_the_runs_leave_half_way_gets_no_profile_but_the_others_still_run():
    baseline, sens, measured = _world(9)

    def cut(df):
        return df[df["distance_m"] < 1.9].reset_index(drop=True)

    runs = [(cut(s), m) for s, m in measured({"h-on_ramp-2": 1.0})]
    rep = _diagnose((cut(baseline[0]), baseline[1]), {n: cut(s) for n, s in sens.items()}, runs)
    assert rep["uncovered_segments"] == ["off_ramp"]
    fz = rep["channels"]["fz_N"]
    assert fz["accepted"][0]["name"] == "segment_profile[ramp_plate]"
    assert set(fz["accepted"][0]["physical"]["coefficients_m"]) == {"on_ramp"}
    assert any(v["name"] == "surface_friction[ramp_plate]" for v in fz["rounds"])


def test_a_leak_of_fz_into_fy_is_found_with_its_coefficient():
    baseline, sens, measured = _world(10)
    rep = _diagnose(baseline, sens, measured({}, leaks={"fy_N": ("fz_N", 0.02)}))
    fy = rep["channels"]["fy_N"]
    assert fy["accepted"][0]["name"] == "crosstalk[fz_N]"
    assert abs(fy["accepted"][0]["physical"]["coefficient"] - 0.02) < 0.25 * 0.02
    assert rep["sensor_crosstalk"] == {"fy_N": {"fz_N": pytest.approx(0.02, rel=0.25)}}
    assert rep["channels"]["fz_N"]["accepted"] == []
    s = apply_sensor_gains(baseline[0], "left", {}, rep["sensor_crosstalk"])
    np.testing.assert_allclose(s["left_fy_N"], baseline[0]["left_fy_N"] + rep["sensor_crosstalk"]["fy_N"]["fz_N"]
                               * baseline[0]["left_fz_N"])


# ----------------------------------------------------------------------------- enveloping

def _enveloping_cases(t_true, noise, seed=3):
    from roadtex.diagnosis.engine import Case

    rng = np.random.default_rng(seed)
    x = np.arange(0.0, 2.0, 1e-3)
    up = 40 * np.sin(2 * np.pi * x / 0.11) * (x > 0.7)          # joints of the block, a stiffer belt
    down = -25 * np.sin(2 * np.pi * x / 0.11 + 0.2) * (x > 0.7)  # a softer one: smaller, not the mirror image
    p = 4000 + 300 * np.sin(2 * np.pi * x / 0.5)
    a, b = 0.5 * (up - down), 0.5 * (up + down)
    cases = []
    for k in range(4):
        m = p + t_true * a + t_true ** 2 * b + noise * rng.standard_normal(x.size)
        cases.append(Case(f"r{k}", k < 2, 1e-3, m, p, meta={"sensitivities": {"env-up": up, "env-down": down}}))
    return cases


def test_enveloping_runs_and_candidate_follow_the_config():
    cfg = {**CFG, "enveloping_probe_factor": 2.0, "enveloping_factor_range": [0.2, 5.0]}
    runs = sensitivity_runs(cfg, SEGMENTS)
    assert runs["env-up"] == {"tyre_factors": {"belt_bending_stiffness_N_m2": 2.0}}
    assert runs["env-down"] == {"tyre_factors": {"belt_bending_stiffness_N_m2": 0.5}}
    cands, _ = macro_candidates(cfg, SEGMENTS, channel="fz_N")
    assert "tyre_enveloping" in [c.name for c in cands]
    assert "env-up" not in sensitivity_runs(CFG, SEGMENTS)
    assert "tyre_enveloping" not in [c.name for c in macro_candidates(CFG, SEGMENTS, channel="fz_N")[0]]


@pytest.mark.parametrize("factor", [0.4, 1.6, 3.0])
def test_enveloping_fit_recovers_the_factor_of_a_quadratic_response(factor):
    """The sum of squares is a quartic in t = log(f) / log(probe): its exact minimiser, inside the nodes
    (t in -1..1) and beyond them, with the Gauss-Newton standard error covering the spread of fits."""
    from roadtex.diagnosis.macro import TyreEnveloping

    cand = TyreEnveloping(2.0, [0.2, 5.0])
    t_true = math.log(factor) / math.log(2.0)
    exact = cand.fit(_enveloping_cases(t_true, 0.0))
    assert exact["exponent"] == pytest.approx(t_true, abs=1e-9)
    assert cand.factor(exact)[0] == pytest.approx(factor, rel=1e-9)
    fits = [cand.fit(_enveloping_cases(t_true, 30.0, seed=s)) for s in range(12)]
    spread = np.std([f["exponent"] for f in fits], ddof=1)
    se = np.median([f["exponent_se"] for f in fits])
    assert 0.4 < se / spread < 3.0, (se, spread)
    case = _enveloping_cases(t_true, 0.0)[3]
    assert np.allclose(cand.apply(case, exact), case.measured)
    assert cand.check([], exact) is None


def test_enveloping_fit_at_the_range_edge_is_rejected():
    from roadtex.diagnosis.macro import TyreEnveloping

    cand = TyreEnveloping(2.0, [0.5, 2.0])  # t in [-1, 1]
    fit = cand.fit(_enveloping_cases(math.log(4.0) / math.log(2.0), 0.0))
    assert fit["exponent"] == pytest.approx(1.0)
    assert "edge" in cand.check([], fit)
    with pytest.raises(ValueError, match="bracket 1"):
        TyreEnveloping(2.0, [1.5, 3.0])
    with pytest.raises(ValueError, match="other than 1"):
        TyreEnveloping(1.0, [0.5, 2.0])


# ----------------------------------------------------------------------------- axle mode

def _mode_cases(f_true, m_true, freqs, masses, seed=5, noise=5.0):
    """Responses of a 'mode' with a resonance at f, of amplitude quadratic in the mass."""
    from roadtex.diagnosis.engine import Case
    from roadtex.diagnosis.macro import mode_run

    rng = np.random.default_rng(seed)
    x = np.arange(0.0, 2.0, 1e-3)
    t = x / 4.0

    def response(f, m):
        ring = np.sin(2 * np.pi * f * t) * np.exp(-((t % 0.1) * 8))
        return (3.0 * m + 0.05 * m * m) * ring

    p = 4000 + 300 * np.sin(2 * np.pi * x / 0.5)
    sens = {mode_run(f, m): response(f, m) for f in freqs for m in masses}
    return [Case(f"r{k}", k < 2, 1e-3, p + response(f_true, m_true) + noise * rng.standard_normal(x.size), p,
                 meta={"sensitivities": sens}) for k in range(4)]


def test_axle_mode_runs_are_named_and_the_fit_finds_frequency_and_mass():
    from roadtex.diagnosis.macro import AxleMode

    cfg = {**CFG, "axle_mode_frequencies_Hz": [8.0, 12.0, 18.0, 27.0], "axle_mode_probe_masses_kg": [4.0, 12.0],
           "axle_mode_damping_ratio": 0.05, "axle_mode_max_mass_kg": 15.0}
    runs = sensitivity_runs(cfg, SEGMENTS)
    assert runs["mode-12Hz-4kg"] == {"axle_mode": {"frequency_Hz": 12.0, "mass_kg": 4.0, "damping_ratio": 0.05}}
    assert sum(n.startswith("mode-") for n in runs) == 8
    assert "axle_mode" in [c.name for c in macro_candidates(cfg, SEGMENTS, channel="fz_N")[0]]
    cand = AxleMode([8.0, 12.0, 18.0, 27.0], [4.0, 12.0], 0.05, 15.0)
    # At a node the quadratic response in the mass is exact: the mass comes back, the node wins.
    fit = cand.fit(_mode_cases(12.0, 7.0, cand.frequencies, cand.masses))
    assert cand.frequencies[int(fit["node"])] == 12.0
    assert fit["mass_kg"] == pytest.approx(7.0, rel=0.01)
    assert 8.0 < fit["frequency_Hz"] < 18.0 and cand.check([], fit) is None
    phys = cand.physical(fit)
    assert phys["node_frequency_Hz"] == 12.0 and phys["mass_kg_se"] > 0


def test_axle_mode_at_the_grid_end_or_mass_limit_is_rejected():
    from roadtex.diagnosis.macro import AxleMode

    cand = AxleMode([8.0, 12.0, 18.0, 27.0], [4.0, 12.0], 0.05, 15.0)
    fit = cand.fit(_mode_cases(8.0, 7.0, cand.frequencies, cand.masses))
    assert "end of the grid" in cand.check([], fit)
    heavy = cand.fit(_mode_cases(12.0, 40.0, cand.frequencies, cand.masses))
    assert heavy["mass_kg"] == pytest.approx(15.0) and "limit" in cand.check([], heavy)
    with pytest.raises(ValueError, match="two different masses"):
        AxleMode([8.0, 12.0, 18.0], [4.0], 0.05, 15.0)
    with pytest.raises(ValueError, match="at least three"):
        AxleMode([8.0, 12.0], [4.0, 12.0], 0.05, 15.0)


def test_axle_mode_extension_round_trips_and_validates():
    ext = ModelExtension.from_dict({"axle_mode": {"frequency_Hz": 14.0, "mass_kg": 6.0, "damping_ratio": 0.05}})
    assert not ext.empty and ext.as_dict()["axle_mode"]["mass_kg"] == 6.0
    with pytest.raises(ValueError, match="axle_mode"):
        ModelExtension.from_dict({"axle_mode": {"frequency_Hz": 14.0, "mass_kg": -1.0, "damping_ratio": 0.05}})
    with pytest.raises(ValueError, match="axle_mode"):
        ModelExtension.from_dict({"axle_mode": {"frequency_Hz": 14.0}})


# ----------------------------------------------------------------------------- run-out

def test_wheel_runout_is_fitted_across_repeats_that_start_at_their_own_wheel_angle():
    """Sensitivities against the simulation's angle, measured repeats offset by their start angles: the
    rotated design recovers the run-out in the encoder's angle; a road feature (the same in every repeat)
    is not a run-out; a case without wheel angles cannot be fitted."""
    from roadtex.diagnosis.engine import Case
    from roadtex.diagnosis.macro import WheelRunout

    x = np.arange(0.0, 3.0, 1e-3)
    th_s = x / 0.38
    k_eff, probe = 5e4, 0.5e-3
    sens = {"ro-1-cos": k_eff * probe * np.cos(th_s), "ro-1-sin": k_eff * probe * np.sin(th_s),
            "ro-2-cos": k_eff * probe * np.cos(2 * th_s), "ro-2-sin": k_eff * probe * np.sin(2 * th_s)}
    a1, b1, a2, b2 = 0.6e-3, -0.3e-3, 0.1e-3, 0.2e-3
    p = 4000 + 100 * np.sin(2 * np.pi * x / 0.7)
    rng = np.random.default_rng(2)
    cases = []
    for k, d in enumerate((0.4, 2.9, 4.4, 1.3)):
        th_m = th_s + d
        dr = a1 * np.cos(th_m) + b1 * np.sin(th_m) + a2 * np.cos(2 * th_m) + b2 * np.sin(2 * th_m)
        m = p + k_eff * dr + 3.0 * rng.standard_normal(x.size)
        cases.append(Case(f"r{k}", k < 2, 1e-3, m, p, meta={"sensitivities": sens, "angle_offset_rad": d}))
    cand = WheelRunout([1, 2], 0.5, 3.0)
    fit = cand.fit(cases)
    phys = cand.physical(fit)
    assert phys["order1_mm"] == pytest.approx(math.hypot(a1, b1) * 1e3, rel=0.01)
    assert phys["phase1_deg"] == pytest.approx(math.degrees(math.atan2(b1, a1)) % 360, abs=1.0)
    assert phys["order2_mm"] == pytest.approx(math.hypot(a2, b2) * 1e3, rel=0.02)
    np.testing.assert_allclose(phys["coefficients_m"], [[a1, b1], [a2, b2]], atol=1e-5)
    assert cand.check(cases, fit) is None
    held = [c for c in cases if not c.training]
    assert all(np.std(c.measured - cand.apply(c, fit)) < 3.5 for c in held)
    # The same wave fixed to the road (every repeat at one phase) fits the training repeats as a run-out
    # of one phase per repeat only: held out at another start angle, it does not carry over.
    road = [dataclasses.replace(c, measured=p + k_eff * a1 * np.cos(th_s)) for c in cases]
    fit_road = cand.fit([c for c in road if c.training])
    assert any(np.std(c.measured - cand.apply(c, fit_road)) > 5 for c in road if not c.training)
    with pytest.raises(ValueError, match="no wheel angle"):
        cand.fit([dataclasses.replace(cases[0], meta={"sensitivities": sens, "angle_offset_rad": None})])
    ro_cfg = {**CFG, "runout_orders": [1], "runout_probe_mm": 0.5, "runout_max_mm": 3.0,
              "runout_min_angle_spread_deg": 30.0}
    assert sensitivity_runs(ro_cfg, SEGMENTS)["ro-1-sin"] == {"wheel_runout": [[0.0, 0.0005]]}
    # Repeats that start at one wheel angle cannot tell a run-out from the road.
    same = [dataclasses.replace(c, meta={**c.meta, "angle_offset_rad": 0.4 + 0.01 * k}) for k, c in enumerate(cases)]
    assert "not told from a road feature" in cand.check(same, cand.fit(same))


def test_candidate_settings_the_runs_would_waste_are_refused_when_the_runs_are_planned():
    base = {**CFG, "axle_mode_frequencies_Hz": [8.0, 12.0, 18.0], "axle_mode_probe_masses_kg": [4.0, 12.0],
            "axle_mode_damping_ratio": 0.05, "axle_mode_max_mass_kg": 15.0}
    trailer = {"unsprung_mass_kg": 50.0, "wheel_mass_kg": 32.0}
    assert len(sensitivity_runs(base, SEGMENTS, trailer)) > 6
    with pytest.raises(ValueError, match="hub's own mass"):
        sensitivity_runs({**base, "axle_mode_max_mass_kg": 20.0}, SEGMENTS, trailer)
    with pytest.raises(ValueError, match="one run name"):
        sensitivity_runs({**base, "axle_mode_frequencies_Hz": [8.0, 12.0, 12.0000001]}, SEGMENTS)
    with pytest.raises(ValueError, match="at least three"):
        sensitivity_runs({**base, "axle_mode_frequencies_Hz": [8.0, 12.0]}, SEGMENTS)
    with pytest.raises(ValueError, match="bracket 1"):
        sensitivity_runs({**CFG, "enveloping_probe_factor": 2.0, "enveloping_factor_range": [1.2, 5.0]}, SEGMENTS)


def test_skid_plan_names_what_a_users_locked_repeats_lack():
    """A user's campaign may number and time its locked-wheel repeats as it likes: the skid channel runs
    only when the split by number and the model's speed work, else the reason says what is missing."""
    assert skid_plan_problem([1, 2, 3, 4], [5.0] * 4, 2, 5.0) is None
    assert skid_plan_problem([1, 5, 7], [5.0] * 3, 1, 5) is None  # numbers need not run 1..n
    assert "3 locked-wheel repeats; it needs training_repeats + 2 = 4" in skid_plan_problem([1, 2, 3], [5.0] * 3,
                                                                                            2, 5.0)
    assert "[1, 1, 3, 4] repeat themselves" in skid_plan_problem([1, 1, 3, 4], [5.0] * 4, 2, 5.0)
    # All above training_repeats: nothing fits; one above: one judge.
    assert "numbered [3, 4, 5, 6]: one up to training_repeats = 2 fits" in skid_plan_problem([3, 4, 5, 6], [5.0] * 4,
                                                                                              2, 5.0)
    assert "numbered [0, 1, 2, 3, 4, 5]" in skid_plan_problem([0, 1, 2, 3, 4, 5], [5.0] * 6, 4, 5.0)
    why = skid_plan_problem([1, 2, 3, 4], [5.0, 5.0, 10.0, 5.0], 2, 5.0)
    assert "locked-wheel runs at [10.0] km/h" in why and "trailer_speed_kmh = 5 km/h" in why


def test_read_skid_names_a_missing_baseline_and_a_bad_run_file(tmp_path):
    from roadtex.diagnosis.macro import read_skid

    assert read_skid([], []) is None
    skid = tmp_path / "skid"
    with pytest.raises(InputError, match=r"skid.*baseline.*\['mu-ramp_plate', 'tyre-k'\]"):
        read_skid([skid / "tyre-k" / "series.parquet", skid / "mu-ramp_plate" / "run.json"], [])
    (skid / "baseline").mkdir(parents=True)
    (skid / "baseline" / "run.json").write_text("{not json")
    with pytest.raises(InputError, match=r"baseline.*run\.json"):
        read_skid([skid / "baseline" / "run.json"], [])


# ----------------------------------------------------------------------------- cross slope

XS_CFG = {**CFG, "channels": ["fz_N", "fy_N", "mx_N_m"], "cross_slope_surfaces": ["ramp_plate"],
          "cross_slope_channel": "mx_N_m", "cross_slope_probes_mm_per_m": [-40, -20, -10, 10, 20, 40]}


def test_a_cross_slope_turns_the_road_about_the_track_and_validates():
    from roadtex.vehicle.extension import cross_slope_field
    grid = RoadGrid(np.zeros((2401, 41)), 1e-3, 0.01, 0.0, -0.2)
    ext = ModelExtension.from_dict({"segment_cross_slope": {"on_ramp": [0.01, 0.03]}})
    z = ext.grid(grid, SEGMENTS, pivot_y_m=0.05).z
    y = grid.y
    # The height under the track is kept; across it the slope is linear from the start's to the end's.
    assert np.abs(z[:, np.argmin(abs(y - 0.05))]).max() < 1e-15
    for i, u in ((300, 0.0), (500, 0.5), (699, 0.9975)):
        slope = np.polyfit(y, z[i], 1)[0]
        assert math.isclose(slope, 0.01 + u * 0.02, rel_tol=1e-9), (i, slope)
    assert np.all(z[:300] == 0) and np.all(z[700:] == 0)
    np.testing.assert_array_equal(z, cross_slope_field(grid.x, y, 0.3, 0.7, [0.01, 0.03], 0.05))
    with pytest.raises(ValueError, match="give pivot_y_m"):
        ext.grid(grid, SEGMENTS)
    for bad in ({"on_ramp": [0.3, 0.0]}, {"on_ramp": [0.01]}, {"on_ramp": "steep"}):
        with pytest.raises(ValueError, match="segment_cross_slope.on_ramp"):
            ModelExtension.from_dict({"segment_cross_slope": bad})
    with pytest.raises(ValueError, match="no segment 'ramp'"):
        ModelExtension.from_dict({"segment_cross_slope": {"ramp": [0.01, 0.01]}}).grid(grid, SEGMENTS, 0.0)


def test_cross_slope_runs_follow_the_config_and_need_their_channel():
    runs = sensitivity_runs(XS_CFG, SEGMENTS)
    xs = sorted(n for n in runs if n.startswith("xs-"))
    assert xs == sorted(f"xs-{s}-{p}" for s in ("on_ramp", "off_ramp") for p in ("m40", "m20", "m10", "p10", "p20", "p40"))
    assert runs["xs-off_ramp-m20"] == {"segment_cross_slope": {"off_ramp": [-0.02, -0.02]}}
    # Without its channel diagnosed the candidate has nothing to be fitted on: no runs, no candidate.
    off = {**XS_CFG, "channels": ["fz_N", "fy_N"]}
    assert not any(n.startswith("xs-") for n in sensitivity_runs(off, SEGMENTS))
    assert "segment_cross_slope[ramp_plate]" not in [c.name for c in macro_candidates(off, SEGMENTS)[0]]
    with pytest.raises(ValueError, match="both signs"):
        sensitivity_runs({**XS_CFG, "cross_slope_probes_mm_per_m": [10, 20]}, SEGMENTS)
    with pytest.raises(ValueError, match="cross_slope_surfaces: 'ice'"):
        sensitivity_runs({**XS_CFG, "cross_slope_surfaces": ["ice"]}, SEGMENTS)


def _saturating(t):
    """A response that saturates with the slope and more one way than the other (as the wheel's Mx does)."""
    return 30.0 * np.tanh(t / 25.0) * (1.0 + 0.2 * np.sign(t))


def _slope_cases(t_true: dict, noise=2.0, seed=0, probes=(-40, -20, -10, 10, 20, 40)):
    from roadtex.diagnosis.engine import Case
    from roadtex.diagnosis.macro import cross_slope_run

    rng = np.random.default_rng(seed)
    x = np.arange(0.0, 2.4, 1e-3)
    shapes = {"on_ramp": np.exp(-0.5 * ((x - 0.55) / 0.08) ** 2) * np.sin(2 * np.pi * x / 0.3),
              "off_ramp": np.exp(-0.5 * ((x - 1.9) / 0.08) ** 2) * np.cos(2 * np.pi * x / 0.25)}
    p = 50 + 20 * np.sin(2 * np.pi * x / 0.7)
    sens = {cross_slope_run(s, v): _saturating(v) * shape for s, shape in shapes.items() for v in probes}
    cases = []
    for k in range(4):
        m = p + sum(_saturating(t_true[s]) * shapes[s] for s in shapes) + noise * rng.standard_normal(x.size)
        cases.append(Case(f"r{k}", k < 2, 1e-3, m, p, meta={"sensitivities": sens}))
    return cases


def test_the_cross_slope_fit_follows_a_saturating_response_and_rejects_the_grid_ends():
    from roadtex.diagnosis.macro import SegmentCrossSlope
    cand = SegmentCrossSlope("ramp_plate", ["on_ramp", "off_ramp"], [-40, -20, -10, 10, 20, 40])
    truth = {"on_ramp": 14.0, "off_ramp": -27.0}
    cases = _slope_cases(truth)
    p = cand.fit(cases[:2])
    # Between grid nodes the response is interpolated: the slope comes back within a few per cent,
    # where a fit linear in the first probe would take the saturation for a smaller slope.
    for s, t in truth.items():
        assert abs(p[f"xs-{s}"] - t) < 0.05 * abs(t), (s, p)
        assert 0 < p[f"xs-{s}_se"] < 0.05 * abs(t)
    assert cand.check(cases, p) is None
    pred = cand.apply(cases[2], p)
    assert np.sqrt(np.mean((cases[2].measured - pred) ** 2)) < 2.5
    # A slope beyond the grid is at its end: the response beyond is unknown.
    steep = _slope_cases({"on_ramp": 70.0, "off_ramp": 0.0})
    q = cand.fit(steep[:2])
    assert q["xs-on_ramp"] == 40.0 and "end of the probed range" in cand.check(steep, q)
    assert {"xs-on_ramp": -40.0, "xs-off_ramp": 0.0} in cand.reach(steep, q)
    with pytest.raises(ValueError, match="both signs"):
        SegmentCrossSlope("ramp_plate", ["on_ramp"], [10, 20])


def test_the_cross_slope_is_fitted_on_its_channel_judged_on_the_later_ones_and_extends_the_model():
    from roadtex.diagnosis.macro import _physical, extended_model
    rep = {"channels": {}}
    verdict = {"name": "segment_cross_slope[ramp_plate]", "round": 0, "mean_gain_pct": 5.0,
               "params": {"xs-on_ramp": 12.0, "xs-on_ramp_se": 1.0, "xs-off_ramp": -18.0, "xs-off_ramp_se": 2.0}}
    phys = _physical(verdict, XS_CFG, {}, SEGMENTS)
    assert phys["slopes_mm_per_m"] == {"on_ramp": 12.0, "off_ramp": -18.0}
    assert phys["mean_slope_mm_per_m"] == pytest.approx(-3.0)
    assert phys["rms_mm_per_m"] == pytest.approx(math.sqrt((144 + 324) / 2))
    for ch in ("fz_N", "mx_N_m", "fy_N"):
        rep["channels"][ch] = {"accepted": [{**verdict, "physical": phys}]} if ch != "fz_N" else {"accepted": []}
    ext, gains, leaks = extended_model(rep["channels"], XS_CFG)
    assert ext["segment_cross_slope"] == {"on_ramp": pytest.approx([0.012, 0.012]), "off_ramp": pytest.approx([-0.018, -0.018])}
    assert rep["channels"]["mx_N_m"]["accepted"][0]["used_in_extension"]
    assert not rep["channels"]["fy_N"]["accepted"][0]["used_in_extension"]
    ModelExtension.from_dict(ext)
    row = {**verdict, "physical": phys, "passed": True, "gain_se_pct": 1.0, "error_before_pct": 80.0,
           "error_after_pct": 40.0, "region_error_before_pct": 90.0, "region_error_after_pct": 30.0, "reason": ""}
    table = macro_table({"channels": {"mx_N_m": {"accepted": [row], "rounds": [row]}}})
    assert table["value"].iloc[0] == pytest.approx(phys["rms_mm_per_m"])
    assert "on_ramp 12 +- 1" in table["main_parameter"].iloc[0] and "off_ramp -18 +- 2" in table["main_parameter"].iloc[0]


def test_a_leak_that_follows_its_source_on_one_segment_only_is_not_a_transducer_leak():
    from roadtex.diagnosis.engine import Case, Crosstalk
    rng = np.random.default_rng(4)
    x = np.arange(0.0, 2.4, 1e-3)
    labels = np.where((x > 0.7) & (x < 1.7), "block", "floor")
    src = 200 + 150 * np.sin(2 * np.pi * x / 0.2)
    p = 10 * np.sin(2 * np.pi * x / 0.9)
    cand = Crosstalk("fx_N")
    for k_block, k_floor, ok in ((0.02, 0.02, True), (0.02, 0.0, False)):
        cases = [Case(f"r{i}", True, 1e-3, p + np.where(labels == "block", k_block, k_floor) * src
                      + 0.2 * rng.standard_normal(x.size), p, labels=labels, meta={"cross": {"fx_N": src}})
                 for i in range(2)]
        params = cand.fit(cases)
        assert set(params) >= {"coefficient[block]", "coefficient[floor]"}
        reason = cand.check(cases, params)
        assert (reason is None) == ok, reason
        if not ok:
            assert "differs between segments" in reason


def _roll_world(seed=0):
    """Baseline and sensitivity runs on Fz, Fy and Mx where only the cross slope moves Mx (saturating)."""
    rng = np.random.default_rng(seed)
    x = np.arange(-0.5, 2.4, 1e-3)
    base = {"fz_N": 3900 + _smooth(rng, x, 250.0), "fy_N": 100 + _smooth(rng, x, 60.0),
            "mx_N_m": 20 + _smooth(rng, x, 15.0)}
    shapes = {s["name"]: np.exp(-0.5 * ((x - 0.5 * (s["x_start_m"] + s["x_end_m"])) / 0.1) ** 2)
              * np.sin(2 * np.pi * x / 0.35) for s in SEGMENTS if s["surface"] == "ramp_plate"}

    def series(chans, dx=0.0):
        d = {"distance_m": x + dx}
        for ch in ("fx_N", "fz_N", "fy_N", "mx_N_m", "my_N_m", "mz_N_m"):
            d[f"left_{ch}"] = chans.get(ch, np.zeros_like(x))
        return pd.DataFrame(d)

    def response(slopes):
        mx = sum((_saturating(v) * shapes[s] for s, v in slopes.items()), np.zeros_like(x))
        return {"fz_N": np.zeros_like(x), "fy_N": 0.5 * mx, "mx_N_m": mx}

    sens = {}
    for name, ext in sensitivity_runs(XS_CFG, SEGMENTS).items():
        if name.startswith("xs-"):
            (seg, pair), = ext["segment_cross_slope"].items()
            change = response({seg: pair[0] * 1e3})
        elif name.startswith("tyre-"):
            change = {"fz_N": 0.08 * (base["fz_N"] - 3900), "fy_N": 0.02 * (base["fy_N"] - 100),
                      "mx_N_m": np.zeros_like(x)}
        else:  # friction and heights: no response here
            change = {ch: 1e-9 * _smooth(rng, x, 1.0) for ch in base}
        sens[name] = series({ch: base[ch] + change[ch] for ch in base})
    baseline = (series(base), {"measured_wheel": "left", "segments": SEGMENTS, "speed_kmh": 5.0})

    def measured(slopes, n=4, noise=1.0):
        out = []
        for r in range(1, n + 1):
            resp = response(slopes)
            chans = {ch: base[ch] + resp[ch] + noise * rng.standard_normal(x.size) for ch in base}
            out.append((series(chans, dx=rng.uniform(-0.02, 0.02)),
                        {"measured_wheel": "left", "speed_kmh": 5.0, "repeat": r, "measurement": f"wft_r{r}"}))
        return out

    return baseline, sens, measured


def test_a_lean_is_fitted_on_mx_first_and_judged_as_fitted_on_fz_and_fy():
    baseline, sens, measured = _roll_world(3)
    truth = {"on_ramp": 14.0, "off_ramp": -27.0}
    rep = _diagnose(baseline, sens, measured(truth), XS_CFG)
    assert rep["cross_slope_channel"] == "mx_N_m"
    mx = rep["channels"]["mx_N_m"]
    # Fz does not respond to the lean here: judged as fitted on Mx, it gains nothing and is not claimed.
    fz = next(v for v in rep["channels"]["fz_N"]["rounds"] if v["name"] == "segment_cross_slope[ramp_plate]")
    assert fz["params"] == mx["accepted"][0]["params"] and not fz["passed"]
    assert rep["channels"]["fz_N"]["accepted"] == []
    first = mx["accepted"][0]
    assert first["name"] == "segment_cross_slope[ramp_plate]"
    for s, t in truth.items():
        assert abs(first["physical"]["slopes_mm_per_m"][s] - t) < 0.1 * abs(t), first["physical"]
    assert mx["error_after_pct"] < 0.5 * mx["error_before_pct"]
    fy = next(v for v in rep["channels"]["fy_N"]["rounds"] if v["name"] == "segment_cross_slope[ramp_plate]")
    assert fy["params"] == first["params"] and fy["passed"]
    assert rep["extension"]["segment_cross_slope"]["off_ramp"] == pytest.approx([first["params"]["xs-off_ramp"] * 1e-3] * 2)
    # With Mx fitted first, the same channel as the profile's: the lean is fitted there.
    same = _diagnose(baseline, sens, measured(truth), {**XS_CFG, "profile_channel": "mx_N_m"})
    assert same["channels"]["mx_N_m"]["accepted"][0]["name"] == "segment_cross_slope[ramp_plate]"
    assert same["extension"]["segment_cross_slope"]


def test_a_segment_the_runs_do_not_see_gets_no_slope():
    from roadtex.diagnosis.engine import Case
    from roadtex.diagnosis.macro import SegmentCrossSlope, cross_slope_run
    cand = SegmentCrossSlope("ramp_plate", ["on_ramp", "off_ramp"], [-40, -20, -10, 10, 20, 40])
    cases = _slope_cases({"on_ramp": 12.0, "off_ramp": 0.0})
    for c in cases:
        for v in (-40, -20, -10, 10, 20, 40):
            c.meta["sensitivities"][cross_slope_run("off_ramp", v)] = np.zeros_like(c.predicted)
    p = cand.fit(cases[:2])
    # A flat sum of squares: the slope nearest zero, no finite error, and not credible.
    assert p["xs-off_ramp"] == 0.0 and not math.isfinite(p["xs-off_ramp_se"])
    assert "not identifiable" in cand.check(cases, p)
    # A sample the sensitivity runs do not cover is not predicted.
    c = cases[2]
    c.meta["sensitivities"][cross_slope_run("on_ramp", 10)][5] = np.nan
    pred = cand.apply(c, p)
    assert np.isnan(pred[5]) and np.isfinite(pred[6])
    with pytest.raises(ValueError, match="one run name"):
        SegmentCrossSlope("ramp_plate", ["on_ramp"], [-10, 10, 10.0000001])


def test_the_measured_worlds_ramps_lean_about_the_road_centre_line_and_the_rest_is_untouched():
    from types import SimpleNamespace

    from roadtex.site.instruments import trailer_runs as tr
    from roadtex.vehicle.road_surface import RoadSurface

    z = np.random.default_rng(0).normal(0, 1e-3, (2401, 41))
    grid = RoadGrid(z, 1e-3, 0.01, 0.0, -0.2)
    segs = [SimpleNamespace(name=s["name"], surface=s["surface"], x_start_m=s["x_start_m"], x_end_m=s["x_end_m"])
            for s in SEGMENTS]
    world = SimpleNamespace(left_road=RoadSurface(grid, mu=1.0), segments=segs)
    rec = tr.EFFECTS["ramp_cross_slope"](world, {"slope_mm_per_m": -15.0}, np.random.default_rng(0))
    dz = world.left_road.grid.z - z
    on_ramp = ((grid.x >= 0.3) & (grid.x < 0.7)) | ((grid.x >= 1.7) & (grid.x < 2.1))
    np.testing.assert_allclose(dz[on_ramp], np.broadcast_to(-0.015 * grid.y, dz[on_ramp].shape), atol=1e-15)
    assert np.all(dz[~on_ramp] == 0) and rec["centre_y_m"] == pytest.approx(0.0)
    with pytest.raises(ValueError, match="ramp_cross_slope"):
        tr.EFFECTS["ramp_cross_slope"](world, {"slope_mm_per_m": 150.0}, np.random.default_rng(0))
