"""Determinism and interruption benchmark: the test config run with -j2, with -j1, a second time
with -j2, through the fake cluster (profiles/fakecluster, the cluster-generic executor), and
once killed during its vehicle jobs then resumed with --rerun-incomplete; every table compared
byte for byte with the first run (the run summary's wall-time columns aside).

Usage (from the repository root)::

    .venv/bin/python bench/hardening_bench.py [out_csv]

Writes ``results/benchmarks/hardening_benchmark.csv`` (or ``out_csv``: one row per run with its wall
time and the tables that differ from the first run) and prints the summary for
docs/performance.md. tests/test_hardening_slow.py asserts the same (``pytest -m slow``).
"""

from __future__ import annotations

import sys
import tempfile
from pathlib import Path

import pandas as pd

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from tests.workflow_runs import REPO, differences, interrupted_run, run_study, table_digests  # noqa: E402


def main(out_csv: str = "results/benchmarks/hardening_benchmark.csv") -> pd.DataFrame:
    rows = []
    with tempfile.TemporaryDirectory(prefix="roadtex-hardening-") as d:
        root = Path(d)
        t = run_study(root / "j2", 2)
        ref = table_digests(root / "j2")
        rows.append({"run": "-j2 (reference)", "wall_s": t, "tables": len(ref), "differing": ""})
        for name, jobs, args in (("-j1", 1, ()), ("-j2 again", 2, ()),
                                 ("profiles/fakecluster (cluster-generic executor)", 2,
                                  ("--profile", str(REPO / "profiles" / "fakecluster")))):
            work = root / f"run{len(rows)}"
            t = run_study(work, jobs, *args)
            diff = differences(ref, table_digests(work))
            rows.append({"run": name, "wall_s": t, "tables": len(ref), "differing": " ".join(diff)})
        info = interrupted_run(root / "killed")
        diff = differences(ref, table_digests(root / "killed"))
        rows.append({"run": f"killed after {info['killed_after_s']:.0f} s during "
                            f"{', '.join(info['vehicle_logs_when_killed'])}"
                            f"{' (outputs marked incomplete)' if info['incomplete_marked'] else ''}; resumed",
                     "wall_s": info["killed_after_s"] + info["resume_s"], "tables": len(ref),
                     "differing": " ".join(diff)})
    df = pd.DataFrame(rows)
    Path(out_csv).parent.mkdir(parents=True, exist_ok=True)
    df.to_csv(out_csv, index=False)
    print(df.to_string(index=False))
    bad = df[df["differing"] != ""]
    print("all tables byte-identical" if bad.empty else f"DIFFERENCES in {len(bad)} runs")
    return df


if __name__ == "__main__":
    main(*sys.argv[1:])
