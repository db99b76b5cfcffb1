"""Workflow tests that need no test-study run of their own: lint and format, the cluster
profiles, the profilometer path, a bad user campaign, the real OpenCRG road and the diagnosis
plans (a file of its own so that the second test worker takes them while the first runs the test
study of tests/test_workflow.py)."""

from __future__ import annotations

import json
import re
import subprocess
import sys

import pandas as pd
import pytest
import yaml

from tests.conftest import REAL_CRG, REPO
from tests.test_workflow import snakemake
from tests.workflow_runs import SNAKEMAKE, planned_jobs

pytestmark = pytest.mark.workflow


def test_snakefmt_and_lint_are_clean(tmp_path):
    """snakefmt --check passes and snakemake --lint finds nothing but the one lint a pip-only
    workflow cannot meet (a conda environment or container per rule: the pinned requirements
    are the environment here; ../shared/notes/snakemake.md)."""
    files = [str(REPO / "Snakefile"), *map(str, sorted((REPO / "workflow" / "rules").glob("*.smk")))]
    fmt = subprocess.run([sys.executable, "-m", "snakefmt", "--check", *files], capture_output=True, text=True)
    assert fmt.returncode == 0, fmt.stdout + fmt.stderr
    proc = subprocess.run([*SNAKEMAKE, "-d", str(tmp_path), "--lint", "--configfile", str(REPO / "config" / "test.yaml")],
                          capture_output=True, text=True, cwd=tmp_path)
    text = proc.stdout + proc.stderr
    lints = re.findall(r"^    \* (.+?):$", text, flags=re.M)
    assert lints, text[-3000:]  # the container lint is always there: the lint ran
    others = [x for x in lints if x != "Specify a conda environment or container for each rule."]
    assert not others, "\n".join(sorted(set(others)))
    assert "Lints for snakefile" not in text, text[-3000:]


def test_the_fake_cluster_runs_jobs_through_the_cluster_executor(tmp_path):
    """profiles/fakecluster: the campaign's core job goes through the cluster-generic executor (a
    job script submitted by submit.sh, polled by status.sh) and succeeds; the whole test config
    through it is bench/hardening_bench.py's (its tables equal the local run's)."""
    import os

    queue = tmp_path / "queue"
    env = {**os.environ, "ROADTEX_FAKECLUSTER_DIR": str(queue)}
    target = "results/campaign/campaign.yaml"
    proc = subprocess.run([*SNAKEMAKE, "-d", str(tmp_path), "--profile", str(REPO / "profiles" / "fakecluster"), target,
                           "--configfile", str(REPO / "config" / "test.yaml")],
                          capture_output=True, text=True, cwd=tmp_path, env=env, timeout=600)
    out = proc.stdout + proc.stderr
    assert proc.returncode == 0, out[-4000:]
    submitted = re.findall(r"Submitted job \d+ with external jobid '(job\w+)'", out)
    assert len(submitted) == 1, out[-3000:]
    assert (queue / f"{submitted[0]}.exit").read_text().strip() == "0"
    assert "generate_campaign" in (queue / f"{submitted[0]}.out").read_text()
    assert (tmp_path / target).is_file()


def test_the_slurm_profile_plans_the_study(tmp_path):
    """profiles/slurm is a valid profile for the slurm executor: a dry run plans every job with the
    profile's resources (no cluster needed to plan)."""
    pytest.importorskip("snakemake_executor_plugin_slurm", reason="snakemake-executor-plugin-slurm not installed")
    proc = subprocess.run([*SNAKEMAKE, "-d", str(tmp_path), "-n", "--profile", str(REPO / "profiles" / "slurm"),
                           "--configfile", str(REPO / "config" / "test.yaml")], capture_output=True, text=True,
                          cwd=tmp_path, timeout=300)
    out = proc.stdout + proc.stderr
    assert proc.returncode == 0, out[-3000:]
    assert re.search(r"^total\s+\d{2,}$", out, flags=re.M), out[-2000:]
    assert not (tmp_path / "results").exists()


def test_profilometer_path_is_validated_against_the_scanner_noise(tmp_path):
    # Without the stereo rig the roads enter as profilometer scans (OpenCRG).
    cfg = tmp_path / "prof.yaml"
    cfg.write_text(yaml.safe_dump({"campaign": {"stereo_rig": {"sections": []}},
                                   "road": {"source": "profilometer", "resolutions_mm": [5]},
                                   "vehicle": {"study": {"tyre_resolution_roads_mm": [1, 5]}}}))
    # Only the road products: the vehicle stage is the same with either road source.
    targets = [f"results/validation/road_{s}.json" for s in ("qc_track", "trailer_block")]
    # (targets before --configfile, which takes every following argument as a config file)
    snakemake(tmp_path, "-j2", *targets, "--configfile", str(REPO / "config" / "test.yaml"), str(cfg))
    for section in ("qc_track", "trailer_block"):
        v = json.loads((tmp_path / "results" / "validation" / f"road_{section}.json").read_text())
        # the 1 mm road is the scan: its error against the truth is the scanner noise
        assert v["rms_error_mm"] == pytest.approx(0.05, rel=0.1)
        assert abs(v["bias_mm"]) < 0.01
    assert not (tmp_path / "results" / "stereo").exists()


def test_bad_user_campaign_fails_before_any_job(tmp_path):
    user = tmp_path / "c"
    user.mkdir()
    (user / "campaign.yaml").write_text("schema_version: 1\ncampaign: {name: x}\nsections: {}\nmeasurements: []\n")
    cfg = tmp_path / "user.yaml"
    cfg.write_text(yaml.safe_dump({"campaign": {"path": str(user)}}))
    proc = subprocess.run([*SNAKEMAKE, "-d", str(tmp_path), "-n", "--configfile", str(cfg)],
                          capture_output=True, text=True, cwd=tmp_path)
    assert proc.returncode != 0
    out = proc.stdout + proc.stderr
    assert "invalid campaign" in out and str(user / "campaign.yaml") in out and "should be non-empty" in out
    assert not (tmp_path / "results").exists()


def test_real_opencrg_road_through_all_road_rules(tmp_path):
    if not REAL_CRG.is_file():
        pytest.skip(f"real OpenCRG road not found at {REAL_CRG} (the project's shared/ folder must sit beside the clone)")
    cfg = yaml.safe_load((REPO / "config" / "real_belgian_block.yaml").read_text())
    cfg["campaign"]["path"] = str(REPO / cfg["campaign"]["path"])
    (tmp_path / "real.yaml").write_text(yaml.safe_dump(cfg))
    snakemake(tmp_path, "-j2", "--configfile", str(tmp_path / "real.yaml"))
    table = pd.read_csv(tmp_path / "results" / "tables" / "road_summary.csv")
    assert list(table["dx_mm"]) == [10, 20, 30]
    assert (table["section"] == "belgian_block").all()
    # a real Belgian block is far rougher than a smooth road: class E or rougher
    assert set(table["iso_class"]) <= set("EFGH")
    assert not (tmp_path / "results" / "validation").exists()


def test_the_diagnosis_is_planned_only_with_enough_repeats(tmp_path):
    """Dry runs: one repeat skips the diagnosis with a message; four repeats plan one sensitivity job per
    perturbed term, the diagnosis, the extended run and its figure; a baseline run the study does not
    have is refused before any job."""
    def dry(extra):
        cfg = tmp_path / "extra.yaml"
        cfg.write_text(yaml.safe_dump(extra))
        return subprocess.run([*SNAKEMAKE, "-d", str(tmp_path), "-n", "--quiet", "rules", "--configfile",
                               str(REPO / "config" / "test.yaml"), str(cfg)], capture_output=True, text=True,
                              cwd=tmp_path)

    one = dry({"campaign": {"wft": {"repeats": 1}}})
    assert one.returncode == 0, one.stderr
    assert "the macro diagnosis is skipped (1 measured trailer repeats" in one.stderr
    assert "diagnose_macro" not in one.stdout
    four = dry({"diagnosis": {"macro": {"profile_terms": 8}}})
    assert four.returncode == 0, four.stderr
    counts = planned_jobs(four.stdout)
    # 2 tyre parameters + 1 friction probe + 8 terms on each of the 2 ramps
    assert counts.get("diagnosis_sensitivity") == 19, four.stdout
    assert counts.get("diagnose_macro") == counts.get("simulate_extended") == counts.get("plot_diagnosis") == 1
    # the locked-wheel repeats: the model's locked baseline, the 2 tyre parameters and the friction probe
    assert counts.get("diagnosis_skid_run") == 4, four.stdout
    few = dry({"campaign": {"wft": {"locked_repeats": 3}}})
    assert few.returncode == 0, few.stderr
    assert "skid channel is skipped (3 locked-wheel repeats" in few.stderr
    assert "diagnosis_skid_run" not in few.stdout
    bad = dry({"diagnosis": {"macro": {"tyre_resolution": "double"}}})
    assert bad.returncode != 0 and "no trailer run at 1 mm" in bad.stdout + bad.stderr
    assert not (tmp_path / "results").exists()
