"""Whole-workflow runs for the determinism and interruption checks (tests/test_hardening_slow.py
and bench/hardening_bench.py share them): run the test config, fingerprint its tables, kill a
run during the vehicle jobs and resume it."""

from __future__ import annotations

import hashlib
import io
import os
import re
import signal
import subprocess
import sys
import time
from pathlib import Path

import pandas as pd

from tests.conftest import REPO

TEST_CONFIG = REPO / "config" / "test.yaml"
SNAKEMAKE = [sys.executable, "-m", "snakemake", "-s", str(REPO / "Snakefile")]

#: Columns of a table that measure the machine, not the study (a run's wall time).
TIMING_COLUMNS = {"vehicle_runs.csv": ["wall_time_s", "real_time_factor"],
                  "vehicle_runs.md": None, "vehicle_runs.html": None}


def run_study(workdir: Path, jobs: int, *args: str, timeout_s: float = 1800) -> float:
    """Run the test config in ``workdir`` with ``-j jobs``; return the wall time, s."""
    workdir.mkdir(parents=True, exist_ok=True)
    t0 = time.perf_counter()
    proc = subprocess.run([*SNAKEMAKE, "-d", str(workdir), f"-j{jobs}", *args, "--configfile", str(TEST_CONFIG)],
                          capture_output=True, text=True, cwd=workdir, timeout=timeout_s)
    if proc.returncode != 0:
        raise AssertionError(f"snakemake -j{jobs} {' '.join(args)} failed:\n{proc.stderr[-4000:]}")
    return time.perf_counter() - t0


def _digest(path: Path) -> str:
    drop = TIMING_COLUMNS.get(path.name, [])
    if drop is None:
        return "timing page: compared through its CSV"
    if drop:
        df = pd.read_csv(path).drop(columns=drop)
        buf = io.StringIO()
        df.to_csv(buf, index=False)
        return hashlib.sha256(buf.getvalue().encode()).hexdigest()
    return hashlib.sha256(path.read_bytes()).hexdigest()


def table_digests(workdir: Path) -> dict[str, str]:
    """SHA-256 of every table the study writes (results/tables and the report's table pages);
    the run summary's timing columns are left out of its digest."""
    files = sorted((workdir / "results" / "tables").glob("*")) + sorted(
        (workdir / "results" / "report" / "tables").glob("*.html"))
    # dotfiles are a writer's temporary files (roadtex.atomic), not tables
    return {f.relative_to(workdir).as_posix(): _digest(f) for f in files if f.is_file() and not f.name.startswith(".")}


def planned_jobs(dry_run_stdout: str) -> dict[str, int]:
    """Jobs per rule of a dry run's job-stats table (``snakemake -n --quiet rules``)."""
    return {k: int(v) for k, v in re.findall(r"^(\w+)\s+(\d+)$", dry_run_stdout, flags=re.M) if k != "total"}


def differences(a: dict[str, str], b: dict[str, str]) -> list[str]:
    return sorted(k for k in set(a) | set(b) if a.get(k) != b.get(k))


def interrupted_run(workdir: Path, jobs: int = 2, timeout_s: float = 1800) -> dict:
    """Start the test config, kill it (SIGKILL to its process group, as a lost node or a closed
    terminal would) once a vehicle run has started, then unlock and resume with
    ``--rerun-incomplete``. Returns what happened (times, the jobs running when killed)."""
    workdir.mkdir(parents=True, exist_ok=True)
    logs = workdir / "results" / "logs" / "simulate_vehicle"
    t0 = time.perf_counter()
    proc = subprocess.Popen([*SNAKEMAKE, "-d", str(workdir), f"-j{jobs}", "--configfile", str(TEST_CONFIG)],
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, cwd=workdir,
                            start_new_session=True)
    killed_with = []
    try:
        while proc.poll() is None and time.perf_counter() - t0 < timeout_s:
            started = sorted(p.name for p in logs.glob("*.log")) if logs.is_dir() else []
            if started:
                # a vehicle job is running: let it get under way, then pull the plug
                time.sleep(1.0)
                killed_with = sorted(p.name for p in logs.glob("*.log"))
                os.killpg(proc.pid, signal.SIGKILL)
                break
            time.sleep(0.2)
    finally:
        if proc.poll() is None and not killed_with:
            os.killpg(proc.pid, signal.SIGKILL)  # timed out: leave nothing running
        proc.wait()
    if not killed_with:
        raise AssertionError("the run ended (or timed out) before any vehicle job started: nothing was interrupted")
    t_kill = time.perf_counter() - t0
    marks = workdir / ".snakemake" / "incomplete"
    incomplete = marks.is_dir() and any(marks.iterdir())
    subprocess.run([*SNAKEMAKE, "-d", str(workdir), "--unlock", "--configfile", str(TEST_CONFIG)],
                   capture_output=True, text=True, cwd=workdir, check=True)
    t_resume = run_study(workdir, jobs, "--rerun-incomplete", timeout_s=timeout_s)
    return {"killed_after_s": t_kill, "vehicle_logs_when_killed": killed_with,
            "incomplete_marked": incomplete, "resume_s": t_resume}
