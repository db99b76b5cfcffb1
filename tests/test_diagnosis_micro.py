"""The micro diagnosis on synthetic drag runs whose estimate is known exactly at every shift.

Each record's table is an analytic function of the master-curve shift, so a
"measured" run made by :func:`roadtex.diagnosis.micro.predict` with a hidden
extension state (a warm-up, a Tg, adhesion, a loss scale) plus correlated
noise is what the diagnosis must explain. The bench's own runs are
exercised by tests/test_diagnosis_micro_bench.py.
"""

import json
import math

import numpy as np
import pytest

from roadtex.diagnosis import micro
from roadtex.diagnosis.macro import report_json
from roadtex.tables.diagnosis_tables import micro_table

CFG = {"training_speeds_m_min": None, "start_region_mm": 40, "shift_range_decades": [-3.0, 3.0],
       "shift_step_decades": 0.25, "ratio_shift_step_decades": 0.5, "loss_scale_range": [0.05, 20.0],
       "master_shift_range_decades": [0.0, 0.0],
       "loss_slope_range": [-1.0, 1.0], "loss_slope_step": 0.05, "tg_range_C": [-70.0, -15.0], "tg_step_K": 2.5,
       "warmup_length_range_mm": [2.0, 200.0],
       "adhesion": {"peak_range_log10_m_s": [-5.0, -1.0], "peak_step_decades": 0.25, "width_decades": 1.5,
                    "max_mu": 2.0},
       "fine_texture": {"tail": "surface", "from_steps": 4.0, "fit_decades": 0.5, "lambda_min_range_mm": [0.005, 0.24],
                        "n_grid": 10},
       "partial_contact": {"edge_drop_range_mm": [0.0, 5.0], "edge_drop_step_mm": 0.25, "max_pressure_factor": 3.0,
                           "pressure_step_decades": 0.1, "load_check_factor": 1.5, "load_check_slack_mm": 0.5,
                           "cop_check_factor": 1.5, "cop_check_slack_mm": 0.25}}
MODEL = {"estimator": "klueppel", "rubber_model": "prony", "tg_C": -40.0, "reference_temperature_C": 20.0}
DELTAS = np.arange(-12, 13) * 0.25
SPEEDS = (1.0, 2.0, 4.0, 6.0, 9.0, 12.0)


def _records(deficit_K=0.0, seed=0):
    """Two surfaces, two displacements, six speeds; 200 windows 1 mm apart."""
    rng = np.random.default_rng(seed)
    x = 0.1 + np.arange(200) * 1e-3
    out = []
    for s, surface in enumerate(("concrete", "paving")):
        texture = 0.3 + 0.08 * np.sin(2 * np.pi * x / 0.023 + s) + 0.04 * rng.standard_normal(x.size)
        for d in (2.0, 3.0):
            level = texture * (1.1 - 0.1 * d)
            for v in SPEEDS:
                # mu rises, then saturates, with the reduced frequency v aT (a broad loss peak): the
                # table of a run is the curve about its own feed.
                u = DELTAS[:, None] + math.log10(v / 60.0) + 1.2
                table = micro.ShiftTable(DELTAS, level[None, :] * (1.0 + 0.6 * np.tanh(0.8 * u)))
                T_after = 20.0 + 1.5 * math.sqrt(v) * d / 2
                out.append(micro.MicroRecord(surface, d, v, x, np.full(x.size, np.nan), table, T_after,
                                             20.0 - deficit_K, T_after))
    return out


def _contact_records(seed=0, exponent=-0.15, loads_edge_drop_m=0.0, cop_edge_drop_m=None):
    """The records at 1, 2 and 3 mm with a pressure table (mu ~ sigma0^exponent), a crowned face and the
    loads of a block tilted by ``loads_edge_drop_m`` (Winkler: k int_0^d A(s) ds, k = 1e6 N/m^3 per m^2);
    with ``cop_edge_drop_m`` the centres of pressure of a block tilted by that (signed) edge drop."""
    from roadtex.diagnosis.micro_records import pressure_nodes
    from roadtex.friction.tilted_face import TiltedFace

    d_m = np.array([1e-3, 2e-3, 3e-3])
    face = TiltedFace(d_m, -np.expm1(-d_m / 0.7e-3))
    nodes = pressure_nodes(CFG)
    out = []
    for r in _records(seed=seed):
        if r.displacement_mm != 3.0:
            continue
        for d in (1.0, 2.0, 3.0):  # each surface's runs at 1, 2 and 3 mm
            pressure = micro.ShiftTable(nodes, np.repeat(10.0 ** (exponent * nodes)[:, None], r.x_m.size, axis=1))
            load = 1e6 * face.load_integral(d * 1e-3, loads_edge_drop_m)
            cop = None if cop_edge_drop_m is None else face.pressure_centre(d * 1e-3, cop_edge_drop_m)
            out.append(micro.MicroRecord(r.surface, d, r.speed_m_min, r.x_m, r.measured, r.table,
                                         r.T_estimate_C, r.T_before_C, r.T_after_C, None, pressure, face, load, cop))
    return out


def _measured(records, state, noise=0.004, seed=1):
    """The records with measurements made by the extended model in ``state`` plus AR(1) noise."""
    rng = np.random.default_rng(seed)
    cases = micro.micro_cases(records, CFG, MODEL)
    for r, c in zip(records, cases):
        e = np.zeros(r.x_m.size)
        for i in range(1, e.size):
            e[i] = 0.6 * e[i - 1] + noise * rng.standard_normal()
        r.measured = micro.predict(c, {**micro.BASE_STATE, **state}) + e
    return records


def _diagnose(records):
    return micro.run_micro_diagnosis(records, CFG, MODEL, z=2.33, min_gain_pct=0.2, max_causes=4)


def test_null_claims_nothing():
    report, frame = _diagnose(_measured(_records(deficit_K=8.0), {}))
    assert report["accepted"] == []
    assert report["error_after_pct"] == report["error_before_pct"]
    np.testing.assert_array_equal(frame["mu_extended"], frame["mu_baseline"])


def test_a_tilted_block_is_found_with_its_edge_drop():
    report, _ = _diagnose(_measured(_contact_records(loads_edge_drop_m=3.5e-3), {"edge_drop_m": 3.5e-3}))
    first = report["accepted"][0]
    assert first["name"] == "partial_contact"
    assert first["params"]["edge_drop_mm"] == pytest.approx(3.5, rel=0.25)
    # The lost contact share, largest at the smallest displacement.
    ratios = first["params"]["contact_ratio"]
    assert ratios["1mm"] > ratios["2mm"] > ratios["3mm"] > 1.0
    assert report["error_after_pct"] < report["error_before_pct"]


def test_a_tilt_raises_the_pressure_and_the_temperature_by_the_lost_contact_share():
    records = _contact_records()
    case = next(c for c in micro.micro_cases(records, CFG, MODEL) if c.meta["displacement_mm"] == 1.0)
    r = case.meta["record"]
    state = {**micro.BASE_STATE, "edge_drop_m": 3e-3}
    ratio = r.face.pressure_ratio(1e-3, 3e-3)
    assert ratio > 1.4  # under two thirds of the aligned contact touches
    # The contact ran hotter by (r - 1) times the frames' rise ...
    np.testing.assert_allclose(micro._temperature(case, state) - micro._temperature(case, micro.BASE_STATE),
                               (ratio - 1.0) * (r.T_after_C - r.T_before_C))
    # ... and the estimate is the one at r times its pressure (here mu ~ sigma0^-0.15), at that temperature.
    hot = {**micro.BASE_STATE, "master_shift_decades": float(
        micro._shifts(case, state)[0][0] - micro._shifts(case, micro.BASE_STATE)[0][0])}
    np.testing.assert_allclose(micro.predict(case, state), micro.predict(case, hot) * ratio ** -0.15, rtol=2e-3)


def test_a_displacement_trend_the_loads_do_not_show_is_not_called_a_tilt():
    # The residual looks like a tilt, but the loads follow the aligned face: the estimate's own trend.
    report, _ = _diagnose(_measured(_contact_records(loads_edge_drop_m=0.0), {"edge_drop_m": 3.5e-3}))
    assert "partial_contact" not in [v["name"] for v in report["accepted"]]
    verdict = next(v for v in report["rounds"] if v["name"] == "partial_contact" and v["round"] == 0)
    assert verdict["params"]["edge_drop_mm"] == pytest.approx(3.5, rel=0.25)
    assert "measured loads allow" in verdict["reason"]


def test_an_aligned_block_claims_no_partial_contact():
    report, _ = _diagnose(_measured(_contact_records(), {}))
    assert report["accepted"] == []
    verdict = next(v for v in report["rounds"] if v["name"] == "partial_contact")
    assert not verdict["passed"]


def test_split_alternates_speeds():
    cases = micro.micro_cases(_records(), CFG, MODEL)
    assert sorted({c.meta["speed_m_min"] for c in cases if c.training}) == [1.0, 4.0, 9.0]
    assert micro.training_speeds(SPEEDS, [2, 6]) == [2.0, 6.0]
    with pytest.raises(ValueError, match="not speeds of the drag tests"):
        micro.training_speeds(SPEEDS, [5])


@pytest.mark.parametrize("length_mm", [15.0, 60.0])
def test_cold_rubber_is_found_with_its_warmup_length(length_mm):
    report, _ = _diagnose(_measured(_records(deficit_K=8.0), {"warmup_length_m": length_mm * 1e-3}))
    first = report["accepted"][0]
    assert first["name"] == "rubber_warmup"
    assert first["params"]["warmup_length_mm"] == pytest.approx(length_mm, rel=0.25)
    # Its gain lies at the start of the runs.
    assert first["region_error_after_pct"] < first["region_error_before_pct"]
    assert report["error_after_pct"] < report["error_before_pct"]


def test_glass_transition_is_found():
    report, _ = _diagnose(_measured(_records(), {"tg_C": -25.0}))
    first = report["accepted"][0]
    assert first["name"] == "flash_temperature"
    assert first["params"]["tg_C"] == pytest.approx(-25.0, abs=0.25 * 15.0)


def test_adhesion_is_found_and_positive():
    state = {"adhesion_mu": 0.3, "adhesion_log10_peak_m_s": -3.0, "adhesion_width_decades": 1.5}
    report, _ = _diagnose(_measured(_records(), state))
    first = report["accepted"][0]
    assert first["name"] == "adhesion"
    # The mean adhesion term over the runs is what the data pin down; the peak trades with the amplitude.
    cases = micro.micro_cases(_records(), CFG, MODEL)
    true_mean = np.mean([np.mean(micro._parts(c, {**micro.BASE_STATE, **state})[1]) * 0.3 for c in cases
                         if c.training])
    assert first["params"]["mean_adhesion_mu"] == pytest.approx(true_mean, rel=0.25)


def test_loss_miscalibration_is_the_baseline_refit():
    report, _ = _diagnose(_measured(_records(), {"loss_scale": 0.6}))
    first = report["accepted"][0]
    assert first["name"] == "baseline_refit"
    assert first["params"]["loss_scale"] == pytest.approx(0.6, rel=0.05)


def test_two_effects_are_both_found():
    state = {"warmup_length_m": 0.03, "loss_scale": 0.7}
    report, frame = _diagnose(_measured(_records(deficit_K=8.0), state))
    names = [v["name"] for v in report["accepted"]]
    assert {"rubber_warmup", "baseline_refit"} <= set(names)
    # The scale is fitted at a grid step of the master curve's position (0.25 decades), hence 10 %.
    assert report["extension"]["loss_scale"] == pytest.approx(0.7, rel=0.1)
    assert abs(report["extension"]["master_shift_decades"]) <= 0.25
    held = frame[~frame["training"]]
    assert np.nanmean(np.abs(held["mu_extended"] - held["mu_measured"])) < np.nanmean(
        np.abs(held["mu_baseline"] - held["mu_measured"]))


def test_unphysical_adhesion_is_rejected():
    # The estimate is too high everywhere: only a negative "adhesion" would fit.
    state = {"adhesion_mu": -0.3, "adhesion_log10_peak_m_s": -3.0, "adhesion_width_decades": 1.5}
    report, _ = _diagnose(_measured(_records(), state))
    rounds = [v for v in report["rounds"] if v["name"] == "adhesion"]
    assert rounds and not rounds[0]["passed"]
    assert "adhesion" not in [v["name"] for v in report["accepted"]]


def test_shift_table_interpolates_in_log_mu_and_clamps():
    t = micro.ShiftTable(np.array([-1.0, 0.0, 1.0]), np.array([[1.0, 0.0], [10.0, 1.0], [100.0, 2.0]]))
    # Log-linear between positive nodes, linear where a node is zero (a flat window).
    np.testing.assert_allclose(t(0.5), [math.sqrt(10.0) * 10.0, math.sqrt(2.0)])
    np.testing.assert_allclose(t(-0.5), [math.sqrt(10.0), 0.5])
    np.testing.assert_allclose(t(5.0), [100.0, 2.0])
    assert t.clamped(5.0) and not t.clamped(0.3)
    with pytest.raises(ValueError, match="increasing"):
        micro.ShiftTable(np.array([0.0, 0.0]), np.zeros((2, 1)))


def test_report_is_strict_json_and_tabulated():
    report, _ = _diagnose(_measured(_records(deficit_K=8.0), {"warmup_length_m": 0.03}))
    back = json.loads(report_json(report))
    assert back["accepted"][0]["name"] == "rubber_warmup"
    table = micro_table(back)
    assert {"baseline_refit", "flash_temperature", "rubber_warmup", "adhesion"} <= set(table["candidate"])
    assert table.loc[table["accepted"], "main_parameter"].iloc[0] == "warmup_length_mm"


def test_a_candidate_needing_shifts_beyond_the_table_is_not_evaluated():
    """The shift table holds its end value beyond its range: a state that asks for more is rejected with
    the range it needed, not scored on clamped estimates; inside the range the candidate's own check holds."""
    from roadtex.diagnosis.micro import LossScale

    cases = micro.micro_cases(_records(), CFG, MODEL)
    cand = LossScale(shift_range=(-4.0, 4.0))
    params = {"loss_scale": 1.2, "loss_scale_se": 0.01, "master_shift_decades": 3.5, "loss_slope": 0.0,
              "log10_reference_speed_m_s": -1.0, "at_grid_edge": False}
    assert "beyond the table" in cand.check(cases, params)
    assert cand.check(cases, {**params, "master_shift_decades": 1.0}) is None
    assert "unphysical" in cand.check(cases, {**params, "master_shift_decades": 1.0, "loss_scale": 50.0})


def test_the_report_and_extended_estimates_read_back_and_draw(tmp_path):
    from roadtex.errors import InputError
    from roadtex.report.diagnosis_figures import causes_figure, micro_figure

    report, frame = _diagnose(_measured(_contact_records(loads_edge_drop_m=3.5e-3), {"edge_drop_m": 3.5e-3}))
    (tmp_path / "micro.json").write_text(report_json(report))
    frame.to_parquet(tmp_path / "ext.parquet", index=False)
    back = micro.read_micro_report(tmp_path / "micro.json")
    assert back["accepted"][0]["name"] == "partial_contact"
    ext = micro.read_micro_extended(tmp_path / "ext.parquet")
    path = micro_figure(back, ext, tmp_path / "fig" / "micro.png")
    assert path.stat().st_size > 20_000
    # each accepted cause carries its evidence: the residual it met and what it explains of it,
    # on a held-out case, and explaining it leaves less
    ev = back["accepted"][0]["evidence"]
    held_ids = {c["case"] for c in back["cases"] if not c["training"]}
    assert ev["case"] in held_ids and ev["axis"] == "x_m" and len(ev["x"]) == len(ev["explained"]) <= 800
    r, e = np.asarray(ev["residual_before"], float), np.asarray(ev["explained"], float)
    ok = np.isfinite(r) & np.isfinite(e)
    assert np.sum((r - e)[ok] ** 2) < 0.5 * np.sum(r[ok] ** 2)
    assert ev["error_after_pct"] < ev["error_before_pct"]
    assert causes_figure([("", v) for v in back["accepted"]], tmp_path / "causes.png", "t").stat().st_size > 20_000
    assert causes_figure([], tmp_path / "none_causes.png", "t").is_file()
    # the figure's own evidence: the accepted cause lowers the held-out error it shows
    held = [c for c in back["cases"] if not c["training"]]
    assert max(c["error_before_pct"] - c["error_after_pct"] for c in held) > 0
    # malformed inputs are named with their field
    bad = dict(back)
    bad["cases"] = [{k: v for k, v in back["cases"][0].items() if k != "surface"}]
    (tmp_path / "bad.json").write_text(report_json(bad))
    with pytest.raises(InputError, match=r"bad.json: cases\[0\].surface"):
        micro.read_micro_report(tmp_path / "bad.json")
    (tmp_path / "bad2.json").write_text(json.dumps({k: v for k, v in json.loads(report_json(back)).items()
                                                    if k != "rounds"}))
    with pytest.raises(InputError, match="bad2.json: rounds"):
        micro.read_micro_report(tmp_path / "bad2.json")
    frame.drop(columns="mu_extended").to_parquet(tmp_path / "bad.parquet", index=False)
    with pytest.raises(InputError, match="bad.parquet: mu_extended"):
        micro.read_micro_extended(tmp_path / "bad.parquet")
    (tmp_path / "junk.parquet").write_text("not parquet")
    with pytest.raises(InputError, match="junk.parquet: file"):
        micro.read_micro_extended(tmp_path / "junk.parquet")
    # with no held-out case there is nothing to show: a clear error, no figure
    none_held = dict(back, cases=[dict(c, training=True) for c in back["cases"]])
    with pytest.raises(ValueError, match="no held-out case"):
        micro_figure(none_held, ext, tmp_path / "none.png")
    assert not (tmp_path / "none.png").exists()


def test_the_candidates_panel_marks_the_accepted_candidate_not_every_passing_one():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from roadtex.report.diagnosis_figures import verdict_panel

    rounds = [dict(round=0, name="baseline_refit", baseline=True, passed=True, mean_gain_pct=1.0, gain_se_pct=0.1),
              dict(round=0, name="adhesion", baseline=False, passed=True, mean_gain_pct=2.0, gain_se_pct=0.2),
              dict(round=0, name="fine_texture", baseline=False, passed=True, mean_gain_pct=1.5, gain_se_pct=0.2),
              dict(round=0, name="rubber_warmup", baseline=False, passed=False, mean_gain_pct=None, gain_se_pct=None),
              dict(round=0, name="flash_temperature", baseline=False, passed=False, mean_gain_pct=0.01,
                   gain_se_pct=0.01, reach_pct=0.05, observable=False)]
    fig, ax = plt.subplots()
    verdict_panel(ax, rounds, [rounds[1]], "t")
    labels = [t.get_text() for t in ax.get_yticklabels()]
    assert "r0 flash_temperature (not observable)" in labels and "r0 adhesion" in labels
    assert [tuple(line.get_data()[0]) for line in ax.lines if line.get_gid() == "reach"] == [(0.05,)]
    assert "accepted: round 0: adhesion" in ax.get_title() and "fine_texture" not in ax.get_title()
    colours = [tuple(round(c, 3) for c in p.get_facecolor()[:3]) for p in ax.patches]
    green = tuple(round(c, 3) for c in matplotlib.colors.to_rgb("tab:green"))
    assert colours.count(green) == 1  # only the accepted bar; the other passing one is lighter
    assert any("not scored" in t.get_text() for t in ax.texts)
    plt.close(fig)


@pytest.mark.parametrize("drop_m", [3.5e-3, -3.5e-3])
def test_the_centre_of_pressure_tells_which_edge_touches(drop_m):
    records = _contact_records(loads_edge_drop_m=abs(drop_m), cop_edge_drop_m=drop_m)
    report, _ = _diagnose(_measured(records, {"edge_drop_m": drop_m}))
    first = report["accepted"][0]
    assert first["name"] == "partial_contact"
    assert first["params"]["edge_drop_mm"] == pytest.approx(drop_m * 1e3, rel=0.25)
    assert first["params"]["edge_drop_cop_mm"] == pytest.approx(drop_m * 1e3, abs=0.25)
    assert first["params"]["sign_from"] == "centre of pressure"


def test_a_tilt_the_centre_of_pressure_does_not_show_is_refused():
    # The friction residual and the loads look like a tilt, but the load acts under the block centre.
    records = _contact_records(loads_edge_drop_m=3.5e-3, cop_edge_drop_m=0.0)
    report, _ = _diagnose(_measured(records, {"edge_drop_m": 3.5e-3}))
    assert "partial_contact" not in [v["name"] for v in report["accepted"]]
    verdict = next(v for v in report["rounds"] if v["name"] == "partial_contact" and v["round"] == 0)
    assert "centres of pressure measured on the force table allow" in verdict["reason"]


def test_a_held_out_run_beyond_the_estimate_s_table_is_not_judged_on_a_clamped_value():
    from roadtex.diagnosis.engine import _score

    cases = micro.micro_cases(_records(), CFG, MODEL)
    cand = micro.LossScale()
    # the master curve moved 10 decades: far beyond the records' +-3 decade tables
    far = {"loss_scale": 1.0, "master_shift_decades": 10.0, "loss_slope": 0.0, "log10_reference_speed_m_s": -2.0}
    with pytest.raises(ValueError, match="beyond the table"):
        cand.apply(cases[0], far)

    class Fixed(micro.LossScale):
        def fit(self, train):
            return far

    train = [c for c in cases if c.training]
    held = [c for c in cases if not c.training]
    before = np.array([c.error_pct() for c in held])
    v = _score(Fixed(), train, held, before, 2.33, 0.2)
    assert not v.passed and v.reason.startswith("not fitted") and "beyond the table" in v.reason
