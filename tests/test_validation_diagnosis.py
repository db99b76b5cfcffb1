"""Scoring the diagnosis against hidden effects (validation only)."""

import pytest

from roadtex.validation.diagnosis import score_diagnosis

EFFECTS = {"macro": [{"name": "ramp_unevenness", "rms_mm": 1.5}, {"name": "ramp_friction", "mu": 0.5}],
           "micro": [{"name": "rubber_warmup", "deficit_K": 8.0, "length_mm": 40}, {"name": "mystery"}]}


def _verdict(name, round_=0, **params):
    return {"name": name, "round": round_, "params": params, "physical": {}}


def test_found_missed_false_claims_and_inherent_causes():
    macro = {"channels": {"fz_N": {"accepted": [
        {**_verdict("segment_profile[ramp_plate]"), "physical": {"rms_mm": 3.6}}]},
        "fy_N": {"accepted": [_verdict("sensor_gain", gain=1.1)]}}}
    micro = {"accepted": [_verdict("adhesion", adhesion_mu=0.2), _verdict("fine_texture", 1, lambda_min_mm=0.04),
                          _verdict("baseline_refit", 2, loss_scale=0.9)]}
    t = score_diagnosis(EFFECTS, {"macro": macro, "micro": micro}).set_index(["stage", "effect", "candidate"],
                                                                           drop=False)
    by = {(r.stage, r.effect if isinstance(r.effect, str) else None,
           r.candidate if isinstance(r.candidate, str) else None): r for r in t.itertuples(index=False)}
    found = by[("macro", "ramp_unevenness", "segment_profile[ramp_plate]")]
    assert found.verdict == "found" and found.true_value == 1.5 and found.found_value == 3.6
    assert by[("macro", "ramp_friction", "surface_friction")].verdict == "missed"
    assert by[("micro", "rubber_warmup", "rubber_warmup")].verdict == "missed"
    # a warm-up with no cold start hidden is the flash heating along the run: inherent, not false
    assert by[("micro", "mystery", None)].verdict == "no candidate"
    assert by[("macro", None, "sensor_gain")].verdict == "false claim"
    assert by[("micro", None, "adhesion")].verdict == "false claim"
    assert by[("micro", None, "fine_texture")].verdict == "inherent"
    assert by[("micro", None, "baseline_refit")].verdict == "re-fit"


def test_a_stage_that_did_not_run_diagnoses_nothing():
    t = score_diagnosis(EFFECTS, {"macro": None, "micro": None})
    assert set(t["verdict"]) == {"not diagnosed", "no candidate"}


def test_a_tilt_is_scored_by_its_size():
    effects = {"micro": [{"name": "partial_contact", "edge_drop_mm": -3.8}]}
    micro = {"accepted": [_verdict("partial_contact", edge_drop_mm=4.1)]}
    row = score_diagnosis(effects, {"micro": micro}).iloc[0]
    assert row.verdict == "found" and row.true_value == 3.8 and row.found_value == 4.1
    assert "which edge" in row.note


def test_a_missed_effect_the_runs_cannot_show_is_not_observable():
    effects = {"macro": [{"name": "ramp_friction", "mu": 0.5}]}

    def rounds(*observable):
        return [{"name": "surface_friction[ramp_plate]", "round": 0, "baseline": False, "observable": o,
                 "reach_pct": 0.05 if o is False else 3.0} for o in observable]

    blind = {"channels": {"fz_N": {"accepted": [], "rounds": rounds(False)},
                          "fy_N": {"accepted": [], "rounds": rounds(False)}}}
    row = score_diagnosis(effects, {"macro": blind}).iloc[0]
    assert row.verdict == "not observable" and "0.05 points" in row.note
    # one channel that could have shown it: the diagnosis missed it
    seen = {"channels": {"fz_N": {"accepted": [], "rounds": rounds(False)},
                         "fy_N": {"accepted": [], "rounds": rounds(True)}}}
    assert score_diagnosis(effects, {"macro": seen}).iloc[0].verdict == "missed"
    # not assessed (no rounds recorded) is no excuse either
    assert score_diagnosis(effects, {"macro": {"channels": {"fz_N": {"accepted": []}}}}).iloc[0].verdict == "missed"


def test_a_tilt_with_its_sign_from_the_centre_of_pressure_is_scored_signed():
    effects = {"micro": [{"name": "partial_contact", "edge_drop_mm": -3.8}]}
    micro = {"accepted": [_verdict("partial_contact", edge_drop_mm=-4.1, sign_from="centre of pressure")]}
    row = score_diagnosis(effects, {"micro": micro}).iloc[0]
    assert row.verdict == "found" and row.true_value == -3.8 and row.found_value == -4.1
    assert "centre of pressure" in row.note


def test_the_roads_own_lean_across_is_measured_from_the_truth_and_scored_as_a_cross_slope():
    import math

    import numpy as np

    from roadtex.surface.grid import RoadGrid
    from roadtex.validation.diagnosis import cross_slope_differences

    segs = [{"name": "floor", "surface": "floor", "x_start_m": 0.0, "x_end_m": 0.3},
            {"name": "on_ramp", "surface": "ramp_plate", "x_start_m": 0.3, "x_end_m": 0.7},
            {"name": "off_ramp", "surface": "ramp_plate", "x_start_m": 0.7, "x_end_m": 1.0}]
    x, y = np.arange(0.0, 1.0, 1e-3), np.arange(-0.2, 0.2001, 1e-3)
    X, Y = np.meshgrid(x, y, indexing="ij")
    truth = RoadGrid(0.05 * X, 1e-3, 1e-3, 0.0, -0.2)
    # The model leans 20 mm/m on the on-ramp, -10 on the off-ramp, each row at its own level; the run
    # levelled it by removing 2 mm/m across.
    lean = np.where(X < 0.7, 0.02, -0.01) * (Y - 0.01) + 0.002 * Y
    model = RoadGrid(0.05 * X + 0.003 * np.sin(40 * X) + lean, 1e-3, 1e-3, 0.0, -0.2)
    d = cross_slope_differences(truth, model, segs, ["ramp_plate"], 0.01, 0.1, model_tilt_y=0.002)
    assert d == {"on_ramp": pytest.approx(-20.0, abs=1e-6), "off_ramp": pytest.approx(10.0, abs=1e-6)}
    macro = {"channels": {"mx_N_m": {"accepted": [
        {**_verdict("segment_cross_slope[ramp_plate]"), "physical": {"rms_mm_per_m": 14.0}}]}}}
    row = score_diagnosis({"macro": []}, {"macro": macro}, {"ramp_cross_slope": d}).iloc[0]
    assert row.effect == "ramp_cross_slope" and row.verdict == "found" and row.found_value == 14.0
    assert math.isclose(row.true_value, math.sqrt((400 + 100) / 2))
    # A configured lean adds to the road's; a road that barely leans is no hidden effect.
    both = score_diagnosis({"macro": [{"name": "ramp_cross_slope", "slope_mm_per_m": 5.0, "rms_mm_per_m": 5.0}]},
                           {"macro": macro}, {"ramp_cross_slope": d}).iloc[0]
    assert math.isclose(both.true_value, math.sqrt((15 ** 2 + 15 ** 2) / 2))
    flat = score_diagnosis({"macro": []}, {"macro": macro}, {"ramp_cross_slope": {"on_ramp": 1.0}})
    assert list(flat.verdict) == ["false claim"]


def test_a_configured_lean_alone_is_scored_by_its_size_with_each_slope_and_its_sign():
    macro = {"channels": {"mx_N_m": {"accepted": [
        {**_verdict("segment_cross_slope[ramp_plate]"),
         "physical": {"rms_mm_per_m": 11.0, "slopes_mm_per_m": {"on_ramp": -11.0}}}]}}}
    row = score_diagnosis({"macro": [{"name": "ramp_cross_slope", "slope_mm_per_m": 12.0}]}, {"macro": macro}).iloc[0]
    assert row.verdict == "found" and row.true_value == 12.0 and row.found_value == 11.0
    assert "on_ramp -11 (true 12)" in row.note and "the sign is wrong on on_ramp" in row.note


def test_the_road_difference_reads_its_files_and_names_a_run_without_its_track(tmp_path):
    import numpy as np

    from roadtex.errors import InputError
    from roadtex.surface.grid import RoadGrid, save_npz
    from roadtex.validation.diagnosis import road_differences
    from tests.test_vehicle_tables import make_run, write_run

    series, meta = make_run("trailer", 1, 5, "standard", length_m=1.0)
    meta["segments"] = [{"name": "floor", "surface": "floor", "x_start_m": 0.0, "x_end_m": 0.3},
                        {"name": "on_ramp", "surface": "ramp_plate", "x_start_m": 0.3, "x_end_m": 0.7},
                        {"name": "off_ramp", "surface": "ramp_plate", "x_start_m": 0.7, "x_end_m": 1.0}]
    x, y = np.arange(0.0, 1.0, 1e-3), np.arange(-0.2, 0.2001, 1e-3)
    X, Y = np.meshgrid(x, y, indexing="ij")
    save_npz(RoadGrid(0.0 * X, 1e-3, 1e-3, 0.0, -0.2), tmp_path / "truth.npz")
    save_npz(RoadGrid(np.where(X < 0.7, 0.01, 0.0) * Y, 1e-3, 1e-3, 0.0, -0.2), tmp_path / "grid.npz")
    paths = write_run(tmp_path, series, {**meta, "track_y_m": 0.0, "levelling": None})
    d = road_differences(tmp_path / "truth.npz", tmp_path / "grid.npz", paths[1], {"uncovered_segments": ["off_ramp"]},
                         ["ramp_plate"], 0.1)
    # The off-ramp the runs did not cover is left out; the on-ramp lacks -10 mm/m.
    assert d == {"ramp_cross_slope": {"on_ramp": pytest.approx(-10.0, abs=1e-6)}}
    bad = write_run(tmp_path, series, meta, "notrack")
    with pytest.raises(InputError, match="notrack.json: track_y_m"):
        road_differences(tmp_path / "truth.npz", tmp_path / "grid.npz", bad[1], {}, ["ramp_plate"], 0.1)
