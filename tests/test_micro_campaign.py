"""The micro campaign of the virtual site: parts, manifest, readers, cross-checks, determinism."""

from __future__ import annotations

import copy
import json
import os
import shutil
import warnings

import numpy as np
import pandas as pd
import pytest
import yaml

from roadtex.campaign.manifest import MANIFEST, TRUTH_DIR, load_campaign
from roadtex.errors import InputError
from roadtex.friction import force_table, imprint, rubber, scan, thermal
from roadtex.site import generate
from roadtex.site.instruments import micro_campaign as micro
from tests.conftest import REPO

# The quadratic calibration's shape error and the Lepton's noise over the block (tests of
# roadtex.friction.thermal hold 0.3 K inside the calibrated range; the runs here sit slightly
# below it and come out within 0.05 K).
RISE_TOLERANCE_K = 0.2
#: The default campaign's tread starts 8 K below the room (rubber_warmup), below the calibration's
#: coldest point (the water glass cools to the room): the quadratic extrapolates there.
EXTRAPOLATED_RISE_TOLERANCE_K = 0.6
MICRO_PARTS = ["micro_scans", "micro_rubber", "micro_thermal_calibration", "micro_drag_concrete",
               "micro_drag_paving"]


def _merge(base, over):
    out = copy.deepcopy(base)
    for k, v in over.items():
        out[k] = _merge(out[k], v) if isinstance(v, dict) and isinstance(out.get(k), dict) else v
    return out


def _test_config() -> dict:
    """The test config's campaign with the micro campaign on and nothing else beyond the core."""
    full = _merge(yaml.safe_load((REPO / "config" / "config.yaml").read_text()),
                  yaml.safe_load((REPO / "config" / "test.yaml").read_text()))
    cfg = {**full["campaign"], "seed": full["seed"]}
    cfg["micro"]["enabled"] = True
    # The stereo and trailer parts are tested elsewhere; without them the core manifest names
    # only the profilometer and the micro files.
    cfg["stereo_rig"]["sections"] = []
    cfg["wft"]["repeats"] = cfg["wft"]["locked_repeats"] = 0
    return cfg


CFG = _test_config()


@pytest.fixture(scope="module")
def generated(tmp_path_factory):
    base = tmp_path_factory.mktemp("micro")
    root = base / "campaign"
    work = base / "cwd"
    work.mkdir()
    cwd = os.getcwd()
    os.chdir(work)  # anything written relative to the working directory would land here
    try:
        for part in ["core", *MICRO_PARTS]:
            generate.generate_part(CFG, root, part)
    finally:
        os.chdir(cwd)
    return base, root


@pytest.fixture(scope="module")
def campaign(generated):
    return load_campaign(generated[1])


def test_parts_are_registered_only_when_enabled():
    assert generate.parts(CFG) == ["core", *MICRO_PARTS]
    off = copy.deepcopy(CFG)
    off["micro"]["enabled"] = False
    assert generate.parts(off) == ["core"]
    assert micro.manifest_entries(off) == []
    del off["micro"]
    assert generate.parts(off) == ["core"]
    no_paving = copy.deepcopy(CFG)
    no_paving["micro"]["drag"]["paving_displacements_mm"] = []
    assert generate.parts(no_paving)[-1] == "micro_drag_concrete"


def test_unknown_and_conflicting_keys_are_refused():
    bad = copy.deepcopy(CFG)
    bad["micro"]["laser_scanner"]["step_um"] = 120
    with pytest.raises(ValueError, match="campaign.micro.laser_scanner.step_um"):
        micro.MicroCampaignSpec.from_config(bad)
    bad = copy.deepcopy(CFG)
    bad["micro"]["drag"]["overrides"] = {"speeds_m_min": [1]}
    with pytest.raises(ValueError, match="overrides.speeds_m_min"):
        micro.MicroCampaignSpec.from_config(bad)


def test_manifest_validates_and_lists_every_micro_file(generated, campaign):
    root = generated[1]
    assert [m.id for m in campaign.micro_scans()] == ["scan_concrete", "scan_paving"]
    assert [m.metadata["surface"] for m in campaign.drag_runs()] == ["concrete"] * 2 + ["paving"] * 2
    assert [m.metadata["displacement_mm"] for m in campaign.drag_runs("paving")] == [3.0, 3.0]
    assert [m.metadata["speed_m_min"] for m in campaign.hysteresis_runs()] == [6.0, 12.0]
    assert [m.metadata["displacement_mm"] for m in campaign.imprints()] == [2.0, 3.0]
    assert campaign.thermal_calibration().id == "thermal_calibration"
    for run in campaign.drag_runs():
        frames = campaign.thermal_frames(run.id)
        assert sorted(frames) == ["after", "before"]
        assert all(f.metadata["calibration"] == "thermal_calibration" for f in frames.values())
    with pytest.raises(InputError, match="not a force_table"):
        campaign.thermal_frames("scan_concrete")
    named = {m.path.relative_to(root).as_posix() for m in campaign.measurements}
    for part in MICRO_PARTS:
        for f in generate.campaign_files(CFG, part):
            assert (root / f).is_file(), f
            assert f.startswith(f"{TRUTH_DIR}/micro/") or f in named, f


def test_files_read_back_with_the_friction_readers(campaign):
    for m in campaign.micro_scans():
        s = scan.read_scan(m.path, expected_step_m=m.dx_mm * 1e-3)
        assert s.dx_m == pytest.approx(0.12e-3) and s.dy_m == pytest.approx(0.12e-3)
        target = m.metadata["target"]
        assert s.x0_m == pytest.approx(target["x0_m"]) and s.y0_m == pytest.approx(target["y0_m"])
        assert 0.5 < s.valid_fraction <= 1.0
    for m in campaign.drag_runs():
        log = force_table.read_force_log(m.path, m.metadata["sample_rate_Hz"])
        assert list(log.columns[:8]) == list(force_table.LOG_COLUMNS)
        assert log.attrs["sample_rate_Hz"] == pytest.approx(m.metadata["sample_rate_Hz"])
        line = m.metadata["drag_line"]
        assert log["x_m"].iloc[0] == pytest.approx(line["x_start_m"], abs=1e-5)
        assert log["x_m"].iloc[-1] == pytest.approx(line["x_end_m"], abs=1e-5)
        assert (log["fz_N"].median() > 0) and (log["fx_N"].median() > 0)
    for m in campaign.hysteresis_runs():
        log = rubber.read_hysteresis_log(m.path)
        assert np.ptp(log["x_m"]) == pytest.approx(2 * m.metadata["amplitude_mm"] * 1e-3, rel=0.01)
        assert 1.0 / np.median(np.diff(log["time_s"])) == pytest.approx(m.metadata["sample_rate_Hz"])
    for m in campaign.imprints():
        assert imprint.contact_area_m2(m.path, m.metadata["scale_line_length_mm"] * 1e-3) > 0
    cal = campaign.thermal_calibration()
    table = pd.read_csv(cal.path)
    assert list(table.columns) == list(micro.CALIBRATION_COLUMNS)
    assert np.all(np.diff(table["time_s"]) == pytest.approx(cal.metadata["interval_s"]))
    assert table["reference_T_C"].iloc[0] > table["reference_T_C"].iloc[-1]
    frames = [thermal.read_lepton_frame(cal.path.parent / f) for f in table["frame"]]
    frames += [thermal.read_lepton_frame(f.path) for run in campaign.drag_runs()
               for f in campaign.thermal_frames(run.id).values()]
    for frame in frames:
        assert frame.shape == (60, 80) and frame.dtype == np.uint16 and frame.max() <= 2 ** 14 - 1


def test_the_calibration_applies_to_the_run_frames(campaign):
    # One Lepton unit takes both: the block is warmer after the run than before.
    cal = campaign.thermal_calibration()
    table = pd.read_csv(cal.path)
    region = cal.metadata["region_px"]
    rows, cols = np.indices((60, 80))
    mask = np.hypot(rows - region["centre_row"], cols - region["centre_col"]) <= region["radius"]
    counts = [thermal.read_lepton_frame(cal.path.parent / f)[mask].mean() for f in table["frame"]]
    fit = thermal.fit_calibration(counts, table["reference_T_C"])
    run = campaign.drag_runs("concrete")[0]
    frames = campaign.thermal_frames(run.id)
    box = frames["after"].metadata["block_region_px"]
    block = np.zeros((60, 80), dtype=bool)
    block[box["row0"] + 2:box["row0"] + box["rows"] - 2, box["col0"] + 2:box["col0"] + box["cols"] - 2] = True
    with warnings.catch_warnings():
        # The block before the run is at room temperature, just below the water's last image.
        warnings.simplefilter("ignore", thermal.CalibrationExtrapolationWarning)
        rise = thermal.temperature_rise(thermal.read_lepton_frame(frames["before"].path),
                                        thermal.read_lepton_frame(frames["after"].path), block, fit)
    truth = json.loads((campaign.root / TRUTH_DIR / "micro" / "force_table" / f"{run.id.removeprefix('drag_')}.json")
                       .read_text())
    true_rise = truth["thermal"]["true_mean_after_C"] - truth["thermal"]["true_mean_before_C"]
    assert true_rise > 0.5
    cold = truth["thermal"]["true_mean_before_C"] < CFG["micro"]["ambient_C"] - 1.0
    assert rise == pytest.approx(true_rise, abs=EXTRAPOLATED_RISE_TOLERANCE_K if cold else RISE_TOLERANCE_K)


def _manifest(root):
    return yaml.safe_load((root / MANIFEST).read_text())


def _edited_copy(generated, tmp_path, edit):
    root = tmp_path / "c"
    shutil.copytree(generated[1], root, ignore=shutil.ignore_patterns(TRUTH_DIR))
    data = _manifest(root)
    edit(data["measurements"])
    (root / MANIFEST).write_text(yaml.safe_dump(data, sort_keys=False))
    return root


def _index(measurements, instrument, role=None):
    return next(i for i, m in enumerate(measurements) if m["instrument"] == instrument
                and (role is None or m.get("role") == role))


@pytest.mark.parametrize("instrument, role, key, value, fragment", [
    ("force_table", None, "scan", "scan_nowhere", "not the id of a laser_scanner"),
    ("force_table", None, "scan", "thermal_calibration", "not the id of a laser_scanner"),
    ("force_table", None, "scan", "scan_paving", "not the concrete"),
    ("thermal_camera", "run", "run", "drag_nowhere", "not the id of a force_table"),
    ("thermal_camera", "run", "run", "scan_concrete", "not the id of a force_table"),
    ("thermal_camera", "run", "calibration", "scan_concrete", "thermal_camera calibration"),
])
def test_cross_checks_name_the_field(generated, tmp_path, instrument, role, key, value, fragment):
    where = {}

    def edit(ms):
        i = _index(ms, instrument, role)
        ms[i]["metadata"][key] = value
        where["i"] = i

    root = _edited_copy(generated, tmp_path, edit)
    with pytest.raises(InputError, match=fragment) as err:
        load_campaign(root)
    assert err.value.field == f"measurements[{where['i']}].metadata.{key}"
    assert str(root / MANIFEST) in str(err.value)


@pytest.mark.parametrize("instrument, role, key", [
    ("force_table", None, "displacement_mm"),
    ("laser_scanner", None, "surface"),
    ("rubber_rig", None, "speed_m_min"),
    ("imprint_camera", None, "scale_line_length_mm"),
    ("thermal_camera", "calibration", "region_px"),
    ("thermal_camera", "run", "frame"),
])
def test_required_metadata_is_named(generated, tmp_path, instrument, role, key):
    def edit(ms):
        del ms[_index(ms, instrument, role)]["metadata"][key]

    with pytest.raises(InputError, match=key):
        load_campaign(_edited_copy(generated, tmp_path, edit))


def test_a_second_before_frame_of_a_run_is_refused(generated, tmp_path):
    def edit(ms):
        i = next(k for k, m in enumerate(ms) if m.get("role") == "run" and m["metadata"]["frame"] == "after")
        ms[i]["metadata"]["frame"] = "before"

    with pytest.raises(InputError, match="already has a before frame") as err:
        load_campaign(_edited_copy(generated, tmp_path, edit))
    assert err.value.field.endswith(".metadata.frame")


def test_x3p_scans_are_accepted_by_the_schema(generated, tmp_path):
    def edit(ms):
        ms[_index(ms, "laser_scanner")]["format"] = "x3p"

    load_campaign(_edited_copy(generated, tmp_path, edit))


def test_nothing_outside_the_campaign_and_truth_only_under_truth(generated, campaign):
    base, root = generated
    assert sorted(p.name for p in base.iterdir()) == ["campaign", "cwd"]
    assert not any((base / "cwd").iterdir())
    assert not [p for p in root.rglob("*") if p.name.startswith(".")], "temporary files left behind"
    cal = campaign.thermal_calibration()
    listed = {(cal.path.parent / f).resolve() for f in pd.read_csv(cal.path)["frame"]}
    named = {m.path.resolve() for m in campaign.measurements} | listed | {(root / MANIFEST).resolve()}
    for path in root.rglob("*"):
        if path.is_file() and path.relative_to(root).parts[0] != TRUTH_DIR:
            assert path.resolve() in named, f"{path.relative_to(root)} is neither a measurement nor under truth/"
    micro_truth = [p for p in (root / TRUTH_DIR / "micro").rglob("*") if p.is_file()]
    assert len(micro_truth) == 2 + 1 + 1 + 2 * len(campaign.drag_runs())


def test_generation_is_deterministic(generated, tmp_path):
    root = generated[1]
    for part in ("micro_rubber", "micro_drag_paving"):
        generate.generate_part(CFG, tmp_path / "again", part)
        for f in generate.campaign_files(CFG, part):
            assert (tmp_path / "again" / f).read_bytes() == (root / f).read_bytes(), f
    # An npz holds zip time stamps: compare its arrays.
    generate.generate_part(CFG, tmp_path / "again", "micro_scans")
    for surface in micro.SURFACES:
        a = np.load(root / micro.scan_file(surface))
        b = np.load(tmp_path / "again" / micro.scan_file(surface))
        for name in a.files:
            np.testing.assert_array_equal(a[name], b[name])


def test_adding_a_speed_leaves_existing_runs_unchanged(generated, tmp_path):
    # Seeds are keyed by what a run is, not by its place in the list.
    more = copy.deepcopy(CFG)
    more["micro"]["rubber_rig"]["speeds_m_min"] = [3, 6, 12]
    generate.generate_part(more, tmp_path / "more", "micro_rubber")
    for f in generate.campaign_files(CFG, "micro_rubber"):
        if f.startswith("micro/hysteresis/"):
            assert (tmp_path / "more" / f).read_bytes() == (generated[1] / f).read_bytes(), f


def test_truth_records_the_configured_effects(generated):
    root = generated[1]
    # The default campaign's effects are the thesis's named causes of the trailer's and the bench's errors.
    recorded = yaml.safe_load((root / TRUTH_DIR / generate.EFFECTS_FILE).read_text())
    assert recorded["micro"] == [{"instrument": "force_table", **e} for e in CFG["micro"]["effects"]]
    assert [e["name"] for e in recorded["macro"]] == [e["name"] for e in CFG["wft"]["effects"]]
    assert all(e["instrument"] == "wheel_force_transducer" for e in recorded["macro"])
    cfg = copy.deepcopy(CFG)
    cfg["wft"]["effects"] = [{"name": "wft_lag", "lag_s": 0.004}]
    assert generate.configured_effects(cfg)["macro"] == [
        {"instrument": "wheel_force_transducer", "name": "wft_lag", "lag_s": 0.004}]
    assert f"{TRUTH_DIR}/{generate.EFFECTS_FILE}" in generate.campaign_files(CFG, "core")
