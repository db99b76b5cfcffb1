"""Hide an effect in the measured trailer world and require the macro diagnosis to find it.

A small seeded campaign (the test config's short block) is recorded in-process
by the measured world's instruments (roadtex/site/instruments/trailer_runs.py),
four repeats per effect; the pipeline's model is the block's true geometry
without the effect at the same tyre resolution, so the null world differs from
the model only by the repeats' noise, lateral track and start mark. Each test
draws the effect's strength at random (seeded) within a realistic range; the
diagnosis must name it first, recover its main parameter within 25 % and lower
the held-out error. The larger sweep is bench/diagnosis_bench.py.
"""

import copy

import numpy as np
import pytest
import yaml

from roadtex.site.trials import merged_config, trial_site
from tests.conftest import REPO





@pytest.fixture(scope="module")
def site():
    full = merged_config(yaml.safe_load((REPO / "config" / "config.yaml").read_text()),
                  yaml.safe_load((REPO / "config" / "test.yaml").read_text()))
    camp = copy.deepcopy(full["campaign"])
    # With the model's locked-wheel runs: the skid trials below need them.
    return trial_site(camp, full["vehicle"], full["diagnosis"], seed=424242, locked=True)


@pytest.fixture(scope="module")
def fast_site():
    """The test block towed at 15 km/h after a 3 m lead-in on the floor, with the study's axle-mode grid and
    run-out candidate.
    At 5 km/h the joints barely excite a mode of tens of hertz (a 12 Hz, 8 kg mode moves the held-out Fz
    error by 0.09 points) and a run-out mostly lifts the wheel against the soft suspension (1 mm: 10 N rms
    against 20-45 N of residual); over the short lead-in the wheel turns half a revolution."""
    study = yaml.safe_load((REPO / "config" / "config.yaml").read_text())
    full = merged_config(study, yaml.safe_load((REPO / "config" / "test.yaml").read_text()))
    camp = copy.deepcopy(full["campaign"])
    camp["wft"]["speed_kmh"], camp["wft"]["start_x_m"] = 15.0, -3.0
    grid = {k: v for k, v in study["diagnosis"]["macro"].items() if k.startswith(("axle_mode_", "runout_"))}
    return trial_site(camp, full["vehicle"], full["diagnosis"], seed=424242, macro=grid)


@pytest.fixture(scope="module")
def roll_site():
    """The test block with the overturning moment diagnosed and the cross-slope candidate on (its probe grid
    the study's): the trials' default channels (Fz, Fy) cannot fit a lean across."""
    full = merged_config(yaml.safe_load((REPO / "config" / "config.yaml").read_text()),
                         yaml.safe_load((REPO / "config" / "test.yaml").read_text()))
    return trial_site(copy.deepcopy(full["campaign"]), full["vehicle"], full["diagnosis"], seed=424242,
                      macro={"channels": ["fz_N", "fy_N", "mx_N_m"], "cross_slope_surfaces": ["ramp_plate"]})


def _measured(site, effects, tmp_path):
    return site.measured(effects, tmp_path)


def _diagnose(site, measured):
    return site.diagnose(measured)


def _draw(seed, lo, hi):
    return float(np.random.default_rng(seed).uniform(lo, hi))


def test_the_null_world_claims_nothing(site, tmp_path):
    rep = _diagnose(site, _measured(site, [], tmp_path))
    for ch, res in rep["channels"].items():
        assert res["accepted"] == [], (ch, [(v["name"], v["mean_gain_pct"], v["gain_se_pct"]) for v in res["accepted"]])


def test_wavy_ramps_are_found_with_their_height(site, tmp_path):
    rms_mm = _draw(1, 0.8, 2.5)
    rep = _diagnose(site, _measured(site, [{"name": "ramp_unevenness", "rms_mm": rms_mm, "min_wavelength_mm": 120,
                                            "max_wavelength_mm": 500}], tmp_path))
    fz = rep["channels"]["fz_N"]
    first = fz["accepted"][0]
    assert first["name"] == "segment_profile[ramp_plate]"
    assert abs(first["physical"]["rms_mm"] - rms_mm) < 0.25 * rms_mm, (first["physical"]["rms_mm"], rms_mm)
    assert fz["error_after_pct"] < fz["error_before_pct"]
    assert first["region_error_after_pct"] < first["region_error_before_pct"]


# Slow; bench/diagnosis_bench.py runs this kind of trial (eight seeds).
@pytest.mark.slow
def test_a_transducer_gain_is_found(site, tmp_path):
    gain = _draw(2, 1.03, 1.10)
    rep = _diagnose(site, _measured(site, [{"name": "wft_gain", "channel": "fz_N", "gain": gain}], tmp_path))
    first = rep["channels"]["fz_N"]["accepted"][0]
    assert first["name"] == "sensor_gain"
    assert abs(first["physical"]["gain"] - gain) < 0.25 * (gain - 1), (first["physical"]["gain"], gain)
    assert rep["channels"]["fy_N"]["accepted"] == []


# Slow; bench/diagnosis_bench.py runs this kind of trial (eight seeds).
@pytest.mark.slow
def test_a_stiffer_tyre_is_not_blamed_on_a_named_cause(site, tmp_path):
    """At 5 km/h over the block a 15-25 % stiffer tyre moves the held-out Fz error by a few hundredths
    of a point (Fz is mostly the static load): below the noise floor of the repeats. The diagnosis must
    then claim nothing, and if the re-fit does pass it must have the right stiffness. (From about 30 %
    the re-fit is found: bench/diagnosis_bench.py.)"""
    factor = _draw(3, 1.15, 1.25)
    rep = _diagnose(site, _measured(site, [{"name": "tyre_calibration", "stiffness_factor": factor}], tmp_path))
    for ch, res in rep["channels"].items():
        assert all(v["name"] == "baseline_refit" for v in res["accepted"]), (ch, res["accepted"])
    for v in rep["channels"]["fz_N"]["accepted"]:
        got = v["physical"]["vertical_stiffness_N_per_m"]["factor"]
        assert abs(got - factor) < 0.25 * (factor - 1), (got, factor)
    refit = rep["channels"]["fz_N"]["rounds"][0]
    assert refit["name"] == "baseline_refit" and refit["mean_gain_pct"] < 0.2


def test_a_transducer_leak_of_fz_into_fy_is_found(site, tmp_path):
    k = _draw(5, 0.01, 0.04)
    rep = _diagnose(site, _measured(site, [{"name": "wft_crosstalk", "from": "fz_N", "to": "fy_N", "coefficient": k}],
                                    tmp_path))
    first = rep["channels"]["fy_N"]["accepted"][0]
    assert first["name"] == "crosstalk[fz_N]"
    assert abs(first["physical"]["coefficient"] - k) < 0.25 * k, (first["physical"], k)
    assert rep["channels"]["fz_N"]["accepted"] == []


def test_a_stiffer_belt_is_found_as_enveloping_with_its_factor(site, tmp_path):
    """A belt 2.5-4 times as stiff in bending (bending length 26-41 % longer) at the same vertical stiffness
    changes how the tyre rides the setts' joints: named first on Fz, its factor within 25 %, judged as it is
    on Fy and not taken for a stiffness or damping re-fit. (A belt twice as stiff moves the held-out Fz error
    by 0.198 points at 5 km/h, just under the 0.2 line; half as stiff, by 0.12 +- 0.09: the fit still finds
    0.41 for 0.4, but the gain is under the noise floor.)"""
    factor = _draw(6, 2.5, 4.0)
    rep = _diagnose(site, _measured(site, [{"name": "tyre_enveloping", "bending_factor": factor}], tmp_path))
    fz = rep["channels"]["fz_N"]
    first = fz["accepted"][0]
    assert first["name"] == "tyre_enveloping", [v["name"] for v in fz["accepted"]]
    assert abs(first["physical"]["factor"] - factor) < 0.25 * factor, (first["physical"], factor)
    assert fz["error_after_pct"] < fz["error_before_pct"]
    assert rep["extension"]["tyre_factors"] == {"belt_bending_stiffness_N_m2": first["physical"]["factor"]}
    assert all(v["name"] == "tyre_enveloping" for v in rep["channels"]["fy_N"]["accepted"])


# Slow (its own site: 36 trailer runs); bench/diagnosis_bench.py runs this kind of trial (eight seeds).
@pytest.mark.slow
def test_an_out_of_round_tyre_is_found_with_its_run_out(fast_site, tmp_path):
    """Each repeat starts at its own wheel angle: the run-out's phase follows the encoder, not the road."""
    a1, a2 = _draw(9, 0.7, 1.5), _draw(10, 0.0, 0.4)
    rep = _diagnose(fast_site, _measured(fast_site, [{"name": "tyre_runout", "order1_mm": a1, "order2_mm": a2}],
                                         tmp_path))
    fz = rep["channels"]["fz_N"]
    first = fz["accepted"][0]
    assert first["name"] == "wheel_runout", [v["name"] for v in fz["accepted"]]
    assert abs(first["physical"]["order1_mm"] - a1) < 0.25 * a1, (first["physical"], a1)
    assert fz["error_after_pct"] < fz["error_before_pct"]
    assert len(rep["extension"]["wheel_runout"]) == 2


# Slow (its own site: 36 trailer runs); bench/diagnosis_bench.py runs this kind of trial (eight seeds).
@pytest.mark.slow
def test_an_axle_mode_is_found_with_its_frequency(fast_site, tmp_path):
    site = fast_site
    f, m = _draw(7, 9.0, 18.0), _draw(8, 5.0, 10.0)
    rep = _diagnose(site, _measured(site, [{"name": "axle_mode", "frequency_Hz": f, "mass_kg": m}], tmp_path))
    fz = rep["channels"]["fz_N"]
    first = fz["accepted"][0]
    assert first["name"] == "axle_mode", [v["name"] for v in fz["accepted"]]
    assert abs(first["physical"]["frequency_Hz"] - f) < 0.25 * f, (first["physical"], f)
    assert fz["error_after_pct"] < fz["error_before_pct"]
    assert rep["extension"]["axle_mode"]["frequency_Hz"] == first["physical"]["frequency_Hz"]


# Slow; bench/diagnosis_bench.py runs this kind of trial (eight seeds).
@pytest.mark.slow
def test_wavy_ramps_and_a_gain_together_are_both_found(site, tmp_path):
    rep = _diagnose(site, _measured(site, [{"name": "ramp_unevenness", "rms_mm": 1.5, "min_wavelength_mm": 120,
                                            "max_wavelength_mm": 500},
                                           {"name": "wft_gain", "channel": "fz_N", "gain": 1.06}], tmp_path))
    names = [v["name"] for v in rep["channels"]["fz_N"]["accepted"]]
    assert "segment_profile[ramp_plate]" in names and "sensor_gain" in names, names


# Slow; bench/diagnosis_bench.py runs this kind of trial (eight seeds).
@pytest.mark.slow
def test_a_ramp_friction_change_is_below_what_free_rolling_runs_can_see(site, tmp_path):
    """The thesis blames the ramp plate's friction for the lateral force on the ramps. A free-rolling,
    straight-running towed tyre barely slides, so a friction change moves its forces by about 1 % of their
    range (mu 1 -> 0.4): no other cause may be claimed in its place, and a friction claim must be right."""
    mu = _draw(4, 0.3, 0.6)
    rep = _diagnose(site, _measured(site, [{"name": "ramp_friction", "mu": mu}], tmp_path))
    for ch, res in rep["channels"].items():
        assert all(v["name"] == "surface_friction[ramp_plate]" for v in res["accepted"]), (ch, res["accepted"])
        for v in res["accepted"]:
            assert abs(v["physical"]["mu"] - mu) < 0.25 * mu, (v["physical"], mu)
    # The candidate was scored on both channels, and what it gained is below the pass line or correct.
    scored = [v for res in rep["channels"].values() for v in res["rounds"] if v["name"].startswith("surface_friction")]
    assert len(scored) >= 2 and all(v["params"] for v in scored)
    # and each says how far its credible range could move the held-out error (observability)
    assert all(v["reach_pct"] is not None and v["observable"] is not None for v in scored)


def test_locked_wheel_runs_find_a_ramp_friction_change_with_its_mu(site, tmp_path):
    """With the wheels locked the tyre slides and the measured wheel's -Fx/Fz is the road's friction: a
    ramp plate that grips less (the thesis's named cause) is named on the skid channel first, its mu within
    25 % (hidden 0.3-0.6), the held-out error falls and the extended model takes that mu; the free-rolling
    channels still name nothing."""
    mu = _draw(5, 0.3, 0.6)
    effects = [{"name": "ramp_friction", "mu": mu}]
    rep = site.diagnose(site.measured(effects, tmp_path), locked=site.measured(effects, tmp_path, brake="locked"))
    skid = rep["channels"]["skid_mu"]
    assert [v["name"] for v in skid["accepted"]] == ["surface_friction[ramp_plate]"], skid["accepted"]
    found = skid["accepted"][0]["physical"]["mu"]
    assert abs(found - mu) < 0.25 * mu, (found, mu)
    assert skid["error_after_pct"] < 0.5 * skid["error_before_pct"]
    assert rep["extension"]["surface_mu"] == {"ramp_plate": pytest.approx(found)}
    # The free-rolling channels cannot see it: nothing else may be claimed there, and a friction claim is right.
    for ch in ("fz_N", "fy_N"):
        for v in rep["channels"][ch]["accepted"]:
            assert v["name"] == "surface_friction[ramp_plate]", (ch, v["name"])
            assert abs(v["physical"]["mu"] - mu) < 0.25 * mu, (ch, v["physical"], mu)
    # The tyre re-fit is the bar there, not a finding (one tyre: its re-fit belongs to the heights' channel).
    assert any(v["name"] == "baseline_refit" for v in skid["rounds"])


def test_skid_runs_are_kept_apart_from_free_ones(site, tmp_path):
    """Free-rolling runs on the skid channel, or locked ones on the force channels, are refused by name."""
    free = site.measured([], tmp_path)
    with pytest.raises(ValueError, match="not 'locked'"):
        site.diagnose(free, locked=free)
    relabelled = [(series, {**meta, "brake": "locked"}) for series, meta in free]
    with pytest.raises(ValueError, match="force channels take free-rolling runs"):
        site.diagnose(relabelled, locked=relabelled)


def test_locked_wheel_runs_of_the_null_world_claim_nothing(site, tmp_path):
    """Locked repeats of a world without effect differ from the model's locked run by noise, track and start
    mark only: no friction change and no re-fit on the skid channel."""
    rep = site.diagnose(site.measured([], tmp_path), locked=site.measured([], tmp_path, draw=1, brake="locked"))
    skid = rep["channels"]["skid_mu"]
    assert skid["accepted"] == [], [(v["name"], v["mean_gain_pct"], v["gain_se_pct"]) for v in skid["accepted"]]
    assert {v["name"] for v in skid["rounds"]} == {"baseline_refit", "surface_friction[ramp_plate]"}


def test_the_null_world_claims_no_lean_across(roll_site, tmp_path):
    rep = _diagnose(roll_site, _measured(roll_site, [], tmp_path))
    assert rep["cross_slope_channel"] == "mx_N_m"
    for ch, res in rep["channels"].items():
        assert res["accepted"] == [], (ch, [(v["name"], v["mean_gain_pct"]) for v in res["accepted"]])


def test_a_ramp_leaning_across_is_found_on_the_overturning_moment_with_its_slope(roll_site, tmp_path):
    """A hand-built ramp leaning 0.3-1.1 degrees either way (a shim under one side). The runs of the test
    block end on the off-ramp, so only the on-ramp's slope is fitted; it is named first on Mx, judged as
    fitted on Fz and Fy, and the extended model carries it."""
    rng = np.random.default_rng(11)
    slope = float(rng.uniform(5.0, 20.0) * rng.choice([-1.0, 1.0]))
    rep = _diagnose(roll_site, _measured(roll_site, [{"name": "ramp_cross_slope", "slope_mm_per_m": slope}], tmp_path))
    mx = rep["channels"]["mx_N_m"]
    first = mx["accepted"][0]
    assert first["name"] == "segment_cross_slope[ramp_plate]", [v["name"] for v in mx["accepted"]]
    found = first["physical"]["slopes_mm_per_m"]["on_ramp"]
    assert abs(found - slope) < 0.25 * abs(slope), (found, slope)
    assert mx["error_after_pct"] < mx["error_before_pct"]
    assert first["region_error_after_pct"] < first["region_error_before_pct"]
    assert rep["extension"]["segment_cross_slope"]["on_ramp"] == pytest.approx([found * 1e-3] * 2)
    # Fitted on Mx first, the lean is judged as it is on Fz: its lift of the tread's edge is not a ramp profile.
    assert all(v["name"] == "segment_cross_slope[ramp_plate]" for v in rep["channels"]["fz_N"]["accepted"])
