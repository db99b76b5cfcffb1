"""End to end: the test config through snakemake -j2 (one run, shared by the module), its artefacts
against the schema, the report in Chromium, a re-run that does nothing, partial re-runs, damaged
inputs and the same processing on a campaign copy without truth/ (the workflow tests that need no
such run are in tests/test_workflow_plans.py)."""

from __future__ import annotations

import json
import math
import re
import shutil
import subprocess
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
import yaml

from roadtex.campaign.manifest import load_campaign
from roadtex.surface.crg import read_crg
from roadtex.surface.grid import load_npz
from tests.conftest import REPO
from tests.workflow_runs import SNAKEMAKE, planned_jobs

pytestmark = pytest.mark.workflow


def snakemake(workdir: Path, *args: str) -> subprocess.CompletedProcess:
    proc = subprocess.run([*SNAKEMAKE, "-d", str(workdir), *args], capture_output=True, text=True, cwd=workdir)
    if proc.returncode != 0:
        raise AssertionError(f"snakemake {' '.join(args)} failed:\n{proc.stdout[-3000:]}\n{proc.stderr[-6000:]}")
    return proc


@pytest.fixture(scope="module")
def generated(tmp_path_factory):
    work = tmp_path_factory.mktemp("generated")
    snakemake(work, "-j2", "--configfile", str(REPO / "config" / "test.yaml"))
    return work


def test_artefacts(generated):
    r = generated / "results"
    table = pd.read_csv(r / "tables" / "road_summary.csv")
    assert set(table["section"]) == {"qc_track", "trailer_block"}
    assert sorted(table["dx_mm"].unique()) == [1, 5, 10]
    assert {"rms_height_mm", "gd0_m3", "iso_class", "iri_m_per_km", "missing_fraction"} <= set(table.columns)
    assert (table["rms_height_mm"] > 1).all() and (table["iri_m_per_km"] > 0).all()
    assert (r / "tables" / "road_summary.md").read_text().startswith("# Road summary")
    for section in ("qc_track", "trailer_block"):
        for res in ("1", "5", "10"):
            grid = load_npz(r / "road" / section / f"grid_{res}mm.npz")
            assert grid.dx == pytest.approx(float(res) * 1e-3)
            crg = read_crg(r / "road" / section / f"road_{res}mm.crg")
            assert crg.shape == grid.shape and not np.isnan(crg.z).any()
            m = json.loads((r / "road" / section / f"metrics_{res}mm.json").read_text())
            assert m["dx_mm"] == pytest.approx(float(res))
            png = r / "figures" / f"road_{section}_{res}mm.png"
            assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and png.stat().st_size > 20_000
    # the roads come from the stereo rig; the ramps it could not see are modelled
    tb = json.loads((r / "stereo" / "trailer_block" / "report.json").read_text())
    assert [x["segment"] for x in tb["ramps"]] == ["on_ramp", "off_ramp"]
    assert all(x["modelled_entirely"] for x in tb["ramps"])
    # the block and the exit floor, each after a dead-reckoned ramp, were tied to the layout's rises
    # (the approach levels the frame and is the datum; the test block's floors are short, so their
    # tilt is not fitted)
    ties = tb["profile_tie"]
    assert "datum" in ties[0]["reason"] and abs(ties[0]["level_mm"]) < 1
    assert len(ties) == 3 and ties[1]["applied"] and ties[2]["applied"] and "tilt" in ties[2]
    grid = load_npz(r / "stereo" / "trailer_block" / "grid.npz")
    segments = {g["name"]: g for g in load_campaign(r / "campaign", check_files=False).sections["trailer_block"]["segments"]}
    for name, level in (("block", segments["on_ramp"]["rise_m"]), ("exit", 0.0)):
        rows = (grid.x > segments[name]["x_start_m"] + 0.02) & (grid.x < segments[name]["x_end_m"] - 0.02)
        assert np.nanmean(grid.z[rows]) == pytest.approx(level, abs=1.5e-3), name  # the exit ran 27 mm low untied
    assert load_npz(r / "road" / "trailer_block" / "grid_1mm.npz").modelled_fraction > 0.2
    assert load_npz(r / "road" / "qc_track" / "grid_1mm.npz").modelled_fraction == 0
    acc = pd.read_csv(r / "tables" / "measurement_accuracy.csv").set_index("section")
    # half-resolution test cameras: looser than the full study's targets, still sub-millimetre
    assert acc.loc["qc_track", "rms_stereo_px"] < 0.3
    assert acc.loc["qc_track", "baseline_error_pct"] < 0.5
    assert acc.loc["qc_track", "stone_rms_error_mm"] < 0.5
    assert acc.loc["qc_track", "stone_coverage"] > 0.8
    assert acc.loc["qc_track", "drift_end_mm"] < 3
    assert (r / "figures" / "measurement_accuracy.png").stat().st_size > 20_000


def test_vehicle_artefacts(generated):
    r = generated / "results"
    runs = pd.read_csv(r / "tables" / "vehicle_runs.csv")
    # 3 roads x standard, half and double on the 1 mm road, 15 km/h on two roads; 3 trailer roads
    assert len(runs) == 10 and runs["stable"].all()
    assert (runs["no_contact_fraction"] == 0).all() and (runs["min_fz_N"] > 1000).all()
    t3 = pd.read_csv(r / "tables" / "table3_quarter_car_road_resolution.csv")
    assert list(t3.columns) == ["window", "channel", "road_5mm_pct", "road_10mm_pct", "unstable_runs"]
    assert len(t3) == 12 and (t3[["road_5mm_pct", "road_10mm_pct"]] > 0).all().all()
    # Fz carries the static load in Eq. 22's denominator: its error is the smallest
    whole = t3[t3["window"] == "whole"].set_index("channel")
    assert whole.loc["Fz", "road_10mm_pct"] < whole.loc["Fx", "road_10mm_pct"]
    t2 = pd.read_csv(r / "tables" / "table2_tyre_resolution.csv")
    assert set(t2["tyre_resolution"]) == {"half", "double"} and set(t2["channel"]) == {"Fx", "Fy", "Fz"}
    assert list(t2.columns) == ["window", "channel", "tyre_resolution", "road_1mm_pct", "unstable_runs"]
    t4 = pd.read_csv(r / "tables" / "table4_trailer_sim_vs_experiment.csv")
    assert (t4["n_repeats"] == 4).all()
    # the alignment found the light gate's start error, well inside the search range
    assert (t4.filter(like="max_abs_offset_mm") < 100).all().all()
    for name in ("table2_tyre_resolution", "quarter_car_speed", "table5_trailer_sim_vs_1mm_sim"):
        assert (r / "tables" / f"{name}.md").read_text().startswith("# ")
    # every thesis table names the config, the seed, the package versions and the commit that made it
    seed = yaml.safe_load((REPO / "config" / "test.yaml").read_text()).get(
        "seed", yaml.safe_load((REPO / "config" / "config.yaml").read_text())["seed"])  # test.yaml merges over it
    sidecars = sorted((r / "tables").glob("table[2-9]_*.json"))
    assert [p.stem for p in sidecars] == sorted(p.stem for p in (r / "tables").glob("table[2-9]_*.csv"))
    assert len(sidecars) == 8
    for path in sidecars:
        side = json.loads(path.read_text())
        assert side["table"] == f"{path.stem}.csv" and side["seed"] == seed
        assert side["config"]["seed"] == seed and len(side["config_sha256"]) == 64
        assert side["packages"]["snakemake"] and side["packages"]["roadtex"]
        assert side["git"]["commit"] is None or len(side["git"]["commit"]) == 40
    assert len({json.loads(p.read_text())["config_sha256"] for p in sidecars}) == 1
    # the thesis's conclusions against ours, every claim either judged or said to be open
    claims = pd.read_csv(r / "tables" / "claims.csv")
    assert len(claims) >= 10 and claims["claim"].is_unique
    judged = claims.dropna(subset=["agree"])
    assert len(judged) >= 5  # the test config's single displacements and scans leave some open
    assert judged[~judged["agree"].astype(bool)]["reason"].str.contains("docs/").all()
    assert (r / "tables" / "claims.md").read_text().startswith("# Claims scorecard")
    series = pd.read_parquet(r / "vehicle" / "trailer" / "1mm_5kmh_standard" / "series.parquet")
    assert {"left_fz_N", "right_fz_N", "left_angle_rad", "distance_m"} <= set(series.columns)
    meta = json.loads((r / "vehicle" / "trailer" / "1mm_5kmh_standard" / "run.json").read_text())
    assert meta["stable"] and meta["real_time_factor"] > 0
    for png in (r / "figures" / "vehicle").glob("*.png"):
        assert png.stat().st_size > 20_000
    assert len(list((r / "figures" / "vehicle").glob("*.png"))) == 5


def test_diagnosis_artefacts(generated):
    from roadtex.diagnosis.macro import read_report
    r = generated / "results"
    report = read_report(r / "diagnosis" / "macro.json")
    # the test campaign's two channels and the skid channel of its four locked-wheel repeats
    assert set(report["channels"]) == {"fz_N", "fy_N", "skid_mu"} and report["training_repeats"] == 2
    assert [c["case"].split(":")[0] for c in report["channels"]["skid_mu"]["cases"]] == [
        f"wft_trailer_5kmh_locked_r{k}" for k in range(1, 5)]
    for res in report["channels"].values():
        assert [c["training"] for c in res["cases"]] == [True, True, False, False]
        assert res["rounds"] and math.isfinite(res["error_before_pct"])
        assert all(v["passed"] for v in res["accepted"])
    # 2 tyre parameters + the ramp plate's friction + 1 term on each ramp
    assert len(list((r / "diagnosis" / "macro" / "sensitivity").glob("*/series.parquet"))) == 5
    table = pd.read_csv(r / "tables" / "diagnosis_macro.csv")
    assert set(table["channel"]) == {"fz_N", "fy_N", "skid_mu"} and table["accepted"].sum() == sum(
        len(v["accepted"]) for v in report["channels"].values())
    ext = json.loads((r / "diagnosis" / "macro" / "extended" / "run.json").read_text())
    assert ext["stable"] and ext["sensor_gains"] == report["sensor_gains"]
    t4 = pd.read_csv(r / "tables" / "table4_trailer_sim_vs_experiment.csv")
    assert t4[["road_1mm_heldout_pct", "extended_1mm_heldout_pct"]].notna().all().all()
    png = r / "figures" / "diagnosis" / "macro.png"
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and png.stat().st_size > 20_000


def test_micro_diagnosis_artefacts(generated):
    r = generated / "results"
    report = json.loads((r / "diagnosis" / "micro.json").read_text())
    # the test config: two speeds, 6 fits and 12 judges, on each surface's one displacement
    assert report["training_speeds_m_min"] == [6.0] and report["heldout_speeds_m_min"] == [12.0]
    assert [c["training"] for c in report["cases"]] == [True, False, True, False]
    assert {v["name"] for v in report["rounds"]} == {"baseline_refit", "flash_temperature", "rubber_warmup",
                                                     "adhesion", "fine_texture", "partial_contact"}
    assert math.isfinite(report["error_before_pct"]) and all(v["passed"] for v in report["accepted"])
    assert report["model"]["estimator"] == "persson" and report["model"]["rubber_model"] == "prony"
    ext = pd.read_parquet(r / "diagnosis" / "micro_extended.parquet")
    assert {"surface", "displacement_mm", "speed_m_min", "training", "x_m", "mu_measured", "mu_baseline",
            "mu_extended"} <= set(ext.columns) and len(ext) > 0
    table = pd.read_csv(r / "tables" / "diagnosis_micro.csv")
    assert table["accepted"].sum() == len(report["accepted"])
    # the generated campaign scores its own diagnosis against the hidden effects
    scored = pd.read_csv(r / "tables" / "diagnosis_validation.csv")
    hidden = scored.dropna(subset=["effect"])
    assert set(hidden["effect"]) == {"ramp_unevenness", "ramp_friction", "rubber_warmup"}
    assert set(hidden["verdict"]) <= {"found", "missed"}
    # the ramp plate's friction: free rolling cannot show it, the locked-wheel repeats' skid channel does
    friction = hidden[hidden["effect"] == "ramp_friction"]
    assert (friction["verdict"] == "found").any() and set(friction["channel"].dropna()) <= {"skid_mu"}, friction
    for name, d in (("table6_concrete_displacement", 2), ("table8_paving_displacement", 3)):
        t = pd.read_csv(r / "tables" / f"{name}.csv")
        assert t[[f"disp{d}_diagnosed_pct", f"disp{d}_extended_pct"]].notna().all().all()
        assert t["diagnosis_heldout"].tolist() == [False, True]


FRICTION_TABLES = ("table6_concrete_displacement", "table7_concrete_resolution", "table8_paving_displacement",
                   "table9_paving_resolution")


def test_friction_artefacts(generated):
    r = generated / "results"
    # the test config: concrete at 2 mm, paving at 3 mm, 6 and 12 m/min, scans at 0.12 and 0.24 mm
    for name in FRICTION_TABLES:
        t = pd.read_csv(r / "tables" / f"{name}.csv")
        assert t["velocity_m_per_min"].tolist() == [6, 12]
        values = t.drop(columns=["velocity_m_per_min", "diagnosis_heldout"], errors="ignore").astype(float)
        assert np.isfinite(values.to_numpy()).all() and (values > 0).all().all()
        assert (r / "tables" / f"{name}.md").read_text().startswith("# Table ")
    assert list(pd.read_csv(r / "tables" / "table7_concrete_resolution.csv").columns)[1:] == [
        "res_0.120mm_pct", "res_0.240mm_pct"]
    # Table 7's 0.120 mm column is Table 6's estimation column (one reference, one grid)
    t6 = pd.read_csv(r / "tables" / "table6_concrete_displacement.csv")
    t7 = pd.read_csv(r / "tables" / "table7_concrete_resolution.csv")
    np.testing.assert_allclose(t7["res_0.120mm_pct"], t6["disp2_estimation_pct"], rtol=1e-5)
    cond = pd.read_csv(r / "tables" / "friction_conditions.csv")
    assert len(cond) == 8
    np.testing.assert_allclose(cond["sigma0_Pa"], cond["fz_N"] / cond["contact_area_m2"], rtol=1e-5)
    # the default campaign's tread starts 8 K below the room's 20 C (rubber_warmup) and warms while
    # sliding: the after frames lie between the cold start and a few kelvin above the room
    assert ((cond["temperature_C"] > 12) & (cond["temperature_C"] < 30)).all()
    mu_cols = [c for c in cond.columns if c.startswith("mu_")]
    assert len(mu_cols) == 4 and np.isfinite(cond[mu_cols].to_numpy()).all() and (cond[mu_cols] > 0).all().all()
    # a hysteresis-only model on the flat block stays within an order of magnitude of the bench's
    # 0.2-0.3 (the thesis's Zener on the cold-started rubber reaches about 4); on the 80 mm paving
    # strip the joint's flanks dominate the Klueppel estimate (docs/friction.md)
    assert (cond.loc[cond["surface"] == "concrete", mu_cols] < 5).all().all()
    rubber = json.loads((r / "friction" / "rubber" / "rubber.json").read_text())
    assert rubber["prony"]["rms_log_residual"] < 0.2
    est = pd.read_parquet(r / "friction" / "estimate" / "concrete" / "d2mm_v6mpm_0.12mm.parquet")
    assert {"x_m", "mu_klueppel_zener", "mu_persson_zener", "mu_klueppel_prony", "mu_persson_prony"} <= set(est)
    assert np.all(np.diff(est["x_m"]) > 0)
    temps = pd.read_csv(r / "friction" / "thermal" / "temperatures.csv")
    assert (temps["rise_K"] > 0).all()
    figures = sorted(p.name for p in (r / "figures" / "friction").glob("*.png"))
    assert figures == ["contact_area.png", "resolution.png", "rubber.png", "temperature_rise.png",
                       "thermal_calibration.png", "traces_concrete.png", "traces_paving.png"]
    for png in (r / "figures" / "friction").glob("*.png"):
        assert png.stat().st_size > 20_000


def _damage(user: Path) -> dict:
    """Break one file per reader of a copied campaign; return target -> (job log, file, what the
    message must say). Each damage is one a real instrument or a careless copy makes."""
    import cv2

    def rows(p):
        return p.read_text().splitlines()

    def write(p, lines):
        p.write_text("\n".join(lines) + "\n")

    out = {}
    crg = user / "profilometer" / "qc_track.crg"
    crg.write_bytes(crg.read_bytes()[: crg.stat().st_size // 2])  # a copy cut short
    out["results/road/qc_track/grid_1mm.npz"] = ("import_road/qc_track_1mm.log", crg.name, "OpenCRG data")
    crg = user / "profilometer" / "trailer_block.crg"
    b = crg.read_bytes()
    i = b.index(b"reference_line_increment")
    crg.write_bytes(b[:i] + b"reference_line_increment  =   5.00000000000000" + b[b.index(b"\n", i):])
    out["results/road/trailer_block/grid_1mm.npz"] = ("import_road/trailer_block_1mm.log", crg.name,
                                                      "dx_mm: file has a step of 5000 mm")
    wft = {k: user / "wft" / f"trailer_5kmh_r{k}.csv" for k in (1, 2, 3, 4)}
    r = rows(wft[1])
    r[100], r[101] = r[101], r[100]
    write(wft[1], r)  # two samples swapped
    write(wft[2], [",".join(x.split(",")[:-1]) for x in rows(wft[2])])  # a channel not exported
    r = rows(wft[3])
    f = r[50].split(",")
    f[3] = "overload"
    r[50] = ",".join(f)
    write(wft[3], r)  # the logger's overload marker in a force column
    text = wft[4].read_text()
    wft[4].write_text(text[: len(text) // 2])  # the log ends mid-row
    for k, what in ((1, "time_s: not strictly increasing"), (2, "right_angle_rad: column missing"),
                    (3, "left_fz_N: value 'overload'"), (4, "is not a finite number")):
        out[f"results/vehicle/measured/wft_trailer_5kmh_r{k}/series.parquet"] = (
            f"import_wft/wft_trailer_5kmh_r{k}.log", wft[k].name, what)
    log = user / "micro" / "force_table" / "concrete_d2mm_v06mpm.csv"
    r = rows(log)
    write(log, r[:200] + r[260:])  # 60 samples lost
    out["results/friction/experiment/concrete/runs.csv"] = ("friction_experiment/concrete.log", log.name,
                                                            "time_s: gap of")
    log = user / "micro" / "force_table" / "paving_d3mm_v06mpm.csv"
    r = rows(log)
    col = r[0].split(",").index("fz_N")
    write(log, [r[0]] + [",".join(v if k != col else str(-abs(float(v))) for k, v in enumerate(x.split(",")))
                         for x in r[1:]])  # the load cell wired with the wrong sign
    out["results/friction/experiment/paving/runs.csv"] = ("friction_experiment/paving.log", log.name, "fz_N")
    scan = user / "micro" / "scans" / "paving.npz"
    with np.load(scan, allow_pickle=False) as npz:
        arrays = {k: npz[k] for k in npz.files}
    arrays["z_m"] = np.full_like(arrays["z_m"], np.nan)
    np.savez(scan, **arrays)  # a scan that saw nothing
    out["results/friction/scans/paving/native.npz"] = ("friction_scan/paving.log", scan.name, "z_m:")
    loop = user / "micro" / "hysteresis" / "v06mpm.csv"
    write(loop, rows(loop)[:5])  # four samples of a loop
    out["results/friction/rubber/rubber.json"] = ("friction_rubber.log", loop.name, "rows:")
    frame = user / "micro" / "thermal" / "paving_d3mm_v06mpm_after.png"
    cv2.imwrite(str(frame), np.zeros((50, 70), dtype=np.uint16))  # not a Lepton's 80 x 60
    out["results/friction/thermal/temperatures.csv"] = ("friction_temperatures.log", frame.name, ": size:")
    (user / "stereo" / "calibration" / "cal_003_left.png").unlink()  # a view not copied
    out["results/stereo/calibration.json"] = ("stereo_calibrate.log", "pairs.csv", "cal_003_left.png not found")
    return out


def test_bad_inputs_fail_cleanly(generated, tmp_path):
    """Twelve damaged files of a user's campaign, one per reader: each job fails naming the file and
    the problem, writes no output (nor a temporary file), the run exits non-zero and nothing the
    user provided is changed by it."""
    user = tmp_path / "user_campaign"
    shutil.copytree(generated / "results" / "campaign", user, ignore=shutil.ignore_patterns("truth", ".*"))
    targets = _damage(user)
    assert len(targets) == 12
    before = {p: p.read_bytes() for p in user.rglob("*") if p.is_file()}
    work = tmp_path / "work"
    work.mkdir()
    cfg = work / "user.yaml"
    # the profilometer roads, so that the road import reads the damaged OpenCRG files
    cfg.write_text(yaml.safe_dump({"campaign": {"path": str(user)}, "road": {"source": "profilometer"}}))
    proc = subprocess.run([*SNAKEMAKE, "-d", str(work), "-j2", "--keep-going", *targets, "--configfile",
                           str(REPO / "config" / "test.yaml"), str(cfg)], capture_output=True, text=True, cwd=work)
    assert proc.returncode != 0
    for target, (log_name, file_name, what) in targets.items():
        assert not (work / target).exists(), target
        text = (work / "results" / "logs" / log_name).read_text()
        assert file_name in text and what in text, (target, text[-2000:])
    leftovers = [p for p in (work / "results").rglob("*") if p.is_file() and (p.suffix == ".tmp" or ".tmp" in p.name)]
    assert not leftovers, leftovers
    assert before == {p: p.read_bytes() for p in user.rglob("*") if p.is_file()}


@pytest.mark.parametrize("edit, field", [
    (lambda m: m["measurements"][0].__setitem__("dx_mm", -1.0), "dx_mm"),
    (lambda m: next(x for x in m["measurements"] if x["instrument"] == "wheel_force_transducer")
     ["metadata"].__setitem__("speed_kmh", -5), "speed_kmh"),
    (lambda m: m["measurements"][0].__setitem__("path", "profilometer/none.crg"), "path"),
    (lambda m: m["measurements"][0].__setitem__("instrument", "tape_measure"), "instrument"),
])
def test_a_bad_manifest_fails_before_any_job(generated, tmp_path, edit, field):
    """Manifest errors (a negative step or speed, a missing file, an unknown instrument) stop the
    run at start, naming the manifest and the field, before any job writes anything."""
    user = tmp_path / "c"
    shutil.copytree(generated / "results" / "campaign", user, ignore=shutil.ignore_patterns("truth", "micro",
                                                                                            "stereo", ".*"))
    manifest = yaml.safe_load((user / "campaign.yaml").read_text())
    manifest["measurements"] = [m for m in manifest["measurements"]
                                if m["instrument"] in ("profilometer", "wheel_force_transducer")]
    edit(manifest)
    (user / "campaign.yaml").write_text(yaml.safe_dump(manifest, sort_keys=False))
    cfg = tmp_path / "user.yaml"
    cfg.write_text(yaml.safe_dump({"campaign": {"path": str(user)}}))
    proc = subprocess.run([*SNAKEMAKE, "-d", str(tmp_path), "-n", "--configfile", str(REPO / "config" / "test.yaml"),
                           str(cfg)], capture_output=True, text=True, cwd=tmp_path)
    out = proc.stdout + proc.stderr
    assert proc.returncode != 0 and "invalid campaign" in out and "campaign.yaml" in out and field in out, out[-3000:]
    assert not (tmp_path / "results").exists()


def test_report_renders_in_headless_chromium(generated, tmp_path):
    """snakemake --report gives a self-contained page; Chromium renders it and shows every figure
    and every table page the study wrote, each with its caption, under the stage categories."""
    from selenium.webdriver.common.by import By
    from selenium.webdriver.support.ui import WebDriverWait

    from tests.browser import headless_chromium

    report = tmp_path / "report.html"
    snakemake(generated, "--report", str(report), "--configfile", str(REPO / "config" / "test.yaml"))
    res = generated / "results"
    figures = sorted(str(p.relative_to(generated)) for p in (res / "figures").rglob("*.png"))
    pages = sorted(str(p.relative_to(generated)) for p in (res / "report" / "tables").glob("*.html"))
    # every table the study wrote has its page
    assert {Path(p).stem for p in pages} == {p.stem for p in (res / "tables").glob("*.csv")}
    assert len(figures) >= 20 and len(pages) >= 15
    # self-contained: nothing is fetched when the page opens
    assert not re.search(r'<(script|link|img|iframe)[^>]*\s(src|href)="(https?:)?//', report.read_text())

    with headless_chromium() as driver:
        driver.get(report.as_uri())
        wait = WebDriverWait(driver, 30)
        wait.until(lambda d: d.execute_script("return typeof app !== 'undefined' && app !== null"))
        entries = driver.execute_script(
            "return Object.fromEntries(Object.entries(results).map(([k, v]) => "
            "[k, {mime: v.mime_type, caption: v.caption, size: v.data_uri.length}]))")
        assert sorted(k for k in entries if k.startswith("results/figures/")) == figures
        assert sorted(k for k in entries if k.startswith("results/report/tables/")) == pages
        for path, e in entries.items():
            assert e["caption"].strip(), f"{path} has no caption"
            assert e["size"] > 1000, f"{path} is not embedded"
        # the workflow description renders, with the config's seed in it
        seed = {**yaml.safe_load((REPO / "config" / "config.yaml").read_text()),
                **yaml.safe_load((REPO / "config" / "test.yaml").read_text())}["seed"]
        body = driver.find_element(By.TAG_NAME, "body").text
        assert "virtual test site" in body and str(seed) in body
        # the stage categories, numbered so that the menu's alphabetical order is the stage order
        cats = driver.execute_script("return Object.keys(categories)")
        assert sorted(cats) == ["1 Roads", "2 Measurement accuracy", "3 Vehicle", "4 Friction", "5 Diagnosis",
                                "6 Tables"], cats
        # the menu is Snakemake's navbar (its <nav>), not the description, which names them too
        menu = driver.find_element(By.TAG_NAME, "nav").text
        for c in cats:
            assert c in menu, (c, menu)
        for path in figures:
            driver.execute_script("app.setView({content: 'img', contentPath: results[arguments[0]].data_uri, "
                                  "resultPath: arguments[0]})", path)
            width = wait.until(lambda d: d.execute_script(
                "const i = document.querySelector('#app img[src^=\"data:image/png\"]');"
                "return i && i.complete && i.src === results[arguments[0]].data_uri ? i.naturalWidth : false", path))
            assert width >= 400, (path, width)
        for path in pages:
            driver.execute_script("app.setView({content: 'html', contentPath: results[arguments[0]].data_uri, "
                                  "resultPath: arguments[0]})", path)
            frame = wait.until(lambda d: d.find_element(By.TAG_NAME, "iframe"))
            driver.switch_to.frame(frame)
            try:
                rows = wait.until(lambda d: d.find_elements(By.CSS_SELECTOR, "table tbody tr"))
                title = driver.find_element(By.TAG_NAME, "h1").text
            finally:
                driver.switch_to.default_content()
            assert rows and title, path
            if Path(path).stem.startswith("table"):
                assert "Table" in title, (path, title)
        driver.save_screenshot(str(tmp_path / "report.png"))


def test_every_artefact_matches_the_declared_schema(generated):
    """Every file the test config's run wrote under results/ is declared in
    workflow/schemas/artefacts.yaml and holds what the declaration says (columns with units and
    ranges, grid shapes, JSON keys, figure sizes); no declared artefact is missing."""
    from roadtex.artefacts import check_results, load_declaration

    counts = check_results(generated, load_declaration(REPO / "workflow" / "schemas" / "artefacts.yaml"))
    assert sum(counts.values()) > 150


def _planned(workdir: Path, *args: str) -> dict[str, int]:
    """Jobs per rule a dry run plans (the job-stats table of ``-n --quiet rules``)."""
    return planned_jobs(snakemake(workdir, "-n", "--quiet", "rules", *args).stdout)


def test_partial_reruns_redo_only_what_depends_on_the_change(generated, tmp_path):
    """Dry runs on the finished test run: a friction parameter changed by content re-plans the
    friction estimates and what reads them, nothing of the roads, vehicles or campaign; forcing one
    vehicle run re-plans that run and its tables and figures, no other run."""
    friction_side = {"friction_estimate", "friction_tables", "plot_friction", "diagnose_micro",
                     "plot_diagnosis_micro", "validate_diagnosis", "claims_scorecard", "report_tables", "all"}
    cfg = tmp_path / "gamma.yaml"
    cfg.write_text(yaml.safe_dump({"friction": {"estimate": {"persson_gamma": 0.9}}}))
    plan = _planned(generated, "--configfile", str(REPO / "config" / "test.yaml"), str(cfg))
    assert plan.get("friction_estimate", 0) >= 4, plan
    assert set(plan) <= friction_side, set(plan) - friction_side
    # a rubber setting reaches the rubber fit too, still nothing upstream of the friction stage
    cfg.write_text(yaml.safe_dump({"friction": {"rubber": {"prony_branches_per_decade": 3.0}}}))
    plan = _planned(generated, "--configfile", str(REPO / "config" / "test.yaml"), str(cfg))
    assert "friction_rubber" in plan and set(plan) <= friction_side | {"friction_rubber"}, plan
    run = "results/vehicle/quarter_car/1mm_5kmh_standard/series.parquet"
    plan = _planned(generated, "--forcerun", run, "--configfile", str(REPO / "config" / "test.yaml"))
    assert plan.get("simulate_vehicle") == 1, plan
    assert set(plan) <= {"simulate_vehicle", "vehicle_tables", "plot_vehicle", "claims_scorecard", "report_tables",
                         "all"}, plan


def test_second_run_has_nothing_to_do(generated):
    proc = snakemake(generated, "-n", "--configfile", str(REPO / "config" / "test.yaml"))
    assert "Nothing to be done" in proc.stdout + proc.stderr
    # and the summary of every output agrees: each is there, none has an update pending
    proc = snakemake(generated, "--summary", "--configfile", str(REPO / "config" / "test.yaml"))
    rows = [line.split("\t") for line in proc.stdout.splitlines() if "\t" in line]
    head, body = rows[0], rows[1:]
    status, plan = head.index("status"), head.index("plan")
    assert len(body) > 100, proc.stdout[-2000:]
    pending = [r[0] for r in body if r[plan] != "no update" or r[status] not in ("ok",)]
    assert not pending, pending[:20]


def test_processing_never_needs_truth(generated, tmp_path):
    # The same campaign without truth/, given as a user's campaign: nothing is generated,
    # nothing is validated, and the road products are the same.
    user = tmp_path / "user_campaign"
    shutil.copytree(generated / "results" / "campaign", user, ignore=shutil.ignore_patterns("truth", ".*"))
    before = {p: p.read_bytes() for p in user.rglob("*") if p.is_file()}
    work = tmp_path / "work"
    work.mkdir()
    cfg = work / "user.yaml"
    cfg.write_text(yaml.safe_dump({"campaign": {"path": str(user)}}))
    # Only what is compared below (figures and exports read results, never the campaign folder; the
    # generated run makes them): keeps the suite under its time limit.
    targets = ["results/tables/road_summary.csv",
               *[f"results/road/qc_track/grid_{res}mm.npz" for res in ("1", "10")],
               *[f"results/tables/{n}.csv" for n in ("table3_quarter_car_road_resolution",
                                                     "table4_trailer_sim_vs_experiment", *FRICTION_TABLES)]]
    proc = snakemake(work, "-j2", *targets, "--configfile", str(REPO / "config" / "test.yaml"), str(cfg))
    assert "generate_campaign" not in proc.stdout + proc.stderr
    assert not (work / "results" / "validation").exists()
    a = pd.read_csv(generated / "results" / "tables" / "road_summary.csv")
    b = pd.read_csv(work / "results" / "tables" / "road_summary.csv")
    pd.testing.assert_frame_equal(a, b)
    for res in ("1", "10"):
        ga = load_npz(generated / "results" / "road" / "qc_track" / f"grid_{res}mm.npz")
        gb = load_npz(work / "results" / "road" / "qc_track" / f"grid_{res}mm.npz")
        # the same to far below the measurement's noise (bit equality is the determinism test's job)
        np.testing.assert_allclose(ga.z, gb.z, rtol=0, atol=1e-7)
    # the vehicle stage reads the user's wheel-force logs and gives the same tables
    for name in ("table3_quarter_car_road_resolution", "table4_trailer_sim_vs_experiment"):
        pd.testing.assert_frame_equal(pd.read_csv(generated / "results" / "tables" / f"{name}.csv"),
                                      pd.read_csv(work / "results" / "tables" / f"{name}.csv"))
    # the friction stage reads the user's bench files and gives the same tables
    for name in FRICTION_TABLES:
        pd.testing.assert_frame_equal(pd.read_csv(generated / "results" / "tables" / f"{name}.csv"),
                                      pd.read_csv(work / "results" / "tables" / f"{name}.csv"))
    # nothing the user provided is modified
    assert before == {p: p.read_bytes() for p in user.rglob("*") if p.is_file()}
