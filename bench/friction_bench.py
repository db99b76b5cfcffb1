"""Friction-stage benchmark: one estimate along a scan, and the stage's jobs from Snakemake's benchmarks.

Usage (from the repository root, after a study has run)::

    .venv/bin/python bench/friction_bench.py [results]

1. Times :func:`roadtex.friction.estimate.window_spectra` (once per surface and
   resolution in the workflow) and :func:`~roadtex.friction.estimate.estimate_from_spectra`
   (once per displacement, speed, rubber model) on the study's processed concrete scan
   (``results/friction/scans/concrete/native.npz``; a synthetic 250 x 40 mm self-affine
   scan at 0.12 mm when the study has not run), best of three.
2. Sums the ``results/benchmarks/friction_*`` job records (wall s, max RSS MB) by rule.

Prints Markdown tables for docs/performance.md.
"""

from __future__ import annotations

import sys
import time
import warnings
from pathlib import Path

import numpy as np
import pandas as pd

from roadtex.friction.estimate import EstimateParams, estimate_from_spectra, window_spectra
from roadtex.friction.scan import read_scan

REPEATS = 3


def _best(fn):
    best, out = float("inf"), None
    for _ in range(REPEATS):
        t = time.perf_counter()
        out = fn()
        best = min(best, time.perf_counter() - t)
    return best, out


def estimate_timing(results: Path) -> None:
    path = results / "friction" / "scans" / "concrete" / "native.npz"
    if path.is_file():
        scan, source = read_scan(path), str(path)
    else:
        sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
        from tests.test_friction_estimate import self_affine_scan

        scan, source = self_affine_scan(), "synthetic self-affine 250 x 40 mm scan"
    params = EstimateParams(tg_C=-40.0)
    t_spec, spectra = _best(lambda: window_spectra(scan, params))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        t_est, _ = _best(lambda: estimate_from_spectra(spectra, 0.1, 0.7e6, 25.0, None, params))
    print(f"Scan: {source}, {scan.shape[0]} x {scan.shape[1]} points at {scan.dx_m * 1e3:.3f} mm, "
          f"{len(spectra)} windows\n")
    print("| step | best of 3, s | per window, ms |\n|---|---|---|")
    print(f"| window spectra (once per surface and resolution) | {t_spec:.2f} | {1e3 * t_spec / len(spectra):.1f} |")
    print(f"| estimate from spectra, Klueppel + Persson, one rubber | {t_est:.3f} | "
          f"{1e3 * t_est / len(spectra):.2f} |\n")


def stage_jobs(results: Path) -> None:
    rows = []
    for tsv in sorted((results / "benchmarks").glob("friction_*/*.tsv")) + sorted(
            (results / "benchmarks").glob("friction_*.tsv")):
        b = pd.read_csv(tsv, sep="\t")
        rule = tsv.parent.name if tsv.parent.name.startswith("friction_") else tsv.stem
        rows.append({"rule": rule, "s": float(b["s"].iloc[0]), "max_rss_MB": float(b["max_rss"].iloc[0])})
    if not rows:
        print("(no friction job benchmarks under", results / "benchmarks", ")")
        return
    df = pd.DataFrame(rows).groupby("rule").agg(jobs=("s", "size"), total_s=("s", "sum"), median_s=("s", "median"),
                                               max_rss_MB=("max_rss_MB", "max")).reset_index()
    print("| rule | jobs | total s | median s | max RSS MB |\n|---|---|---|---|---|")
    for r in df.itertuples():
        print(f"| {r.rule} | {r.jobs} | {r.total_s:.1f} | {r.median_s:.2f} | {r.max_rss_MB:.0f} |")
    print(f"| all benchmarked friction jobs | {int(df['jobs'].sum())} | {df['total_s'].sum():.1f} | | |")


if __name__ == "__main__":
    res = Path(sys.argv[1]) if len(sys.argv) > 1 else Path("results")
    estimate_timing(res)
    stage_jobs(res)
