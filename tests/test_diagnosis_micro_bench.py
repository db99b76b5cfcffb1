"""Hidden bench effects: drag tests on the virtual force table, the diagnosis must name what was hidden.

A small paving bench (roadtex.site.micro_trials: the 200 mm strip over the
joint, two displacements, eight speeds, a 0.1 mm true surface) whose model is the world's own friction table
at the after frame's temperature, so the only difference is the hidden
effect (and the flash heating along the run, which the model's single
temperature leaves out). Strengths are drawn from a seeded generator within
a realistic range. What the bench can and cannot tell apart is itself a
result (docs/diagnosis.md): this rubber's hysteresis friction is nearly flat
in the reduced speed, so a cold start alone changes it by a few per cent
(below the bench's noise), and at one room temperature a Tg error is a
uniform shift of the master curve, which the rubber's re-fit explains as
well.
"""

import numpy as np
import pytest
import yaml

from roadtex.diagnosis.micro import run_micro_diagnosis
from roadtex.site.instruments import force_table as ft
from roadtex.site.instruments.laser_scanner import ScanTargetsSpec
from roadtex.site.micro_trials import TRIAL_DIAGNOSIS, MicroTrial
from roadtex.site.sections import build_site
from tests.conftest import REPO

CFG = yaml.safe_load((REPO / "config" / "config.yaml").read_text())
SPEEDS = (2.0, 3.0, 4.0, 6.0, 8.0, 10.0, 12.0, 12.5)
NAMED = {"flash_temperature", "rubber_warmup", "adhesion", "fine_texture", "partial_contact"}


@pytest.fixture(scope="module")
def trial():
    site = build_site(CFG["campaign"], CFG["seed"])
    # The study's 200 mm strip over two setts and their joint: a warm-up needs the length to show.
    spec = ft.DragTestSpec(true_step_m=0.1e-3, scan_targets=ScanTargetsSpec())
    line = ft.drag_lines(site, spec)["paving"]
    return MicroTrial(site[line.section], line, spec, (2e-3, 3e-3), SPEEDS)


def _diagnose(trial, effects, seed, truth=None):
    records, seen = trial.run(effects, seed)
    if truth is not None:
        truth.update(seen)
    report, _ = run_micro_diagnosis(records, TRIAL_DIAGNOSIS, trial.model, z=2.33, min_gain_pct=0.2, max_causes=4)
    return report


def _named(report):
    return [v["name"] for v in report["accepted"] if v["name"] in NAMED]


def test_null_bench_names_no_cause(trial):
    report = _diagnose(trial, [], seed=1)
    assert _named(report) == []


def test_adhesion_is_named_first_with_its_size(trial):
    rng = np.random.default_rng(11)
    mu = float(rng.uniform(0.1, 0.3))
    peak = float(rng.uniform(-3.5, -2.5))
    truth = {}
    report = _diagnose(trial, [{"name": "adhesion", "mu": mu, "log10_peak_speed_m_s": peak}], seed=2, truth=truth)
    first = report["accepted"][0]
    assert first["name"] == "adhesion"
    # The term the training runs' sliding contact saw, at their own temperatures (the trial's truth).
    train = SPEEDS[::2]
    seen = np.mean([a for (d, v), a in truth["adhesion"].items() if v in train])
    assert first["params"]["mean_adhesion_mu"] == pytest.approx(seen, rel=0.25)
    assert report["error_after_pct"] < report["error_before_pct"] / 3


def test_cold_rubber_with_adhesion_are_both_found(trial):
    rng = np.random.default_rng(12)
    length = float(rng.uniform(30, 50))
    effects = [{"name": "rubber_warmup", "deficit_K": 12.0, "length_mm": length}, {"name": "adhesion", "mu": 0.2}]
    report = _diagnose(trial, effects, seed=3)
    names = _named(report)
    assert names[:2] == ["adhesion", "rubber_warmup"]
    warm = next(v for v in report["accepted"] if v["name"] == "rubber_warmup")
    assert warm["params"]["warmup_length_mm"] == pytest.approx(length, rel=0.25)
    assert warm["region_error_after_pct"] < warm["region_error_before_pct"]


# Slow; bench/diagnosis_micro_bench.py runs this kind of trial (ten seeds).
@pytest.mark.slow
def test_cold_rubber_alone_is_below_the_noise_floor_and_nothing_else_is_blamed(trial):
    # The thesis's cold first block, 8 K over 40 mm: hysteresis friction flat in v aT barely notices.
    report = _diagnose(trial, [{"name": "rubber_warmup", "deficit_K": 8.0, "length_mm": 40}], seed=4)
    assert set(_named(report)) <= {"rubber_warmup"}
    warm = next(v for v in report["rounds"] if v["name"] == "rubber_warmup" and v["round"] == 0)
    assert warm["mean_gain_pct"] < 1.0


# Slow; bench/diagnosis_micro_bench.py runs this kind of trial (ten seeds).
@pytest.mark.slow
def test_a_tg_error_is_explained_as_the_rubber_or_the_flash_temperature(trial):
    report = _diagnose(trial, [{"name": "rubber_tg", "tg_C": -10.0}], seed=5)
    first = report["accepted"][0]
    assert first["name"] in {"baseline_refit", "flash_temperature"}
    assert set(_named(report)) <= {"flash_temperature"}
    assert report["error_after_pct"] < report["error_before_pct"]


# A tilted block (effect partial_contact) on the concrete at the thesis's 1, 2 and 3 mm and twelve speeds:
# the model takes its pressure as the study's estimate does (the measured load over the aligned contact).
CONTACT_SPEEDS = tuple(float(v) for v in range(1, 13))
CONTACT_DIAGNOSIS = {**TRIAL_DIAGNOSIS, "partial_contact": {**TRIAL_DIAGNOSIS["partial_contact"],
                                                            "max_pressure_factor": 2.5, "pressure_step_decades": 0.2}}


@pytest.fixture(scope="module")
def contact_trial():
    site = build_site(CFG["campaign"], CFG["seed"])
    spec = ft.DragTestSpec(true_step_m=0.1e-3, scan_targets=ScanTargetsSpec())
    line = ft.drag_lines(site, spec)["concrete"]
    return MicroTrial(site[line.section], line, spec, (1e-3, 2e-3, 3e-3), CONTACT_SPEEDS)


# Slow (25 s); bench/diagnosis_micro_bench.py runs this kind of trial with its null.
@pytest.mark.slow
def test_a_tilted_block_is_fitted_and_only_the_tilt_or_the_rubber_is_blamed(contact_trial):
    """Persson's friction barely depends on the pressure at 1 mm (the contact share P ~ sigma0 cancels the
    loss term's 1 / sigma0), so even a block whose trailing edge stands 3.5-4.5 mm back (under half the
    face touching at 1 mm) changes mu by 2-4 %, against per-run load-cell offsets of the same size at
    1 mm: the tilt is fitted well, but a re-fit of the rubber's level explains about as much of the
    held-out error and is named first in about half of such benches (docs/diagnosis.md)."""
    rng = np.random.default_rng(13)
    drop = float(rng.choice([-1.0, 1.0]) * rng.uniform(3.5, 4.5))
    records, _ = contact_trial.run([{"name": "partial_contact", "edge_drop_mm": drop}], seed=6,
                                   contact_cfg=CONTACT_DIAGNOSIS)
    report, _ = run_micro_diagnosis(records, CONTACT_DIAGNOSIS, contact_trial.model, z=2.33, min_gain_pct=0.2,
                                    max_causes=4)
    tilt = next(v for v in report["rounds"] if v["name"] == "partial_contact" and v["round"] == 0)
    # the size from the friction, the edge from the force table's centre of pressure
    assert tilt["params"]["edge_drop_mm"] == pytest.approx(drop, rel=0.25)
    assert tilt["params"]["edge_drop_cop_mm"] == pytest.approx(drop, rel=0.25)
    assert tilt["passed"]
    assert report["accepted"][0]["name"] in {"partial_contact", "baseline_refit"}
    assert set(_named(report)) <= {"partial_contact"}
    assert report["error_after_pct"] < report["error_before_pct"]


@pytest.mark.slow
def test_an_aligned_block_on_the_contact_bench_is_not_called_tilted(contact_trial):
    records, _ = contact_trial.run([], seed=7, contact_cfg=CONTACT_DIAGNOSIS)
    report, _ = run_micro_diagnosis(records, CONTACT_DIAGNOSIS, contact_trial.model, z=2.33, min_gain_pct=0.2,
                                    max_causes=4)
    assert _named(report) == []
    # the aligned block's centre of pressure lags the CNC by the block's shear only: no edge drop
    tilt = next(v for v in report["rounds"] if v["name"] == "partial_contact" and v["round"] == 0)
    assert abs(tilt["params"]["edge_drop_cop_mm"]) <= 0.5
