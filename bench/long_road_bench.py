"""Long roads: time and peak memory of the road products and a quarter-car run against road length
(up to the 100 m of a Gerotek-length Belgian paving at 1 mm) and against tyre resolution.

Usage (from the repository root)::

    .venv/bin/python bench/long_road_bench.py [lengths_m ...]

For each length (default 5 10 25 50 100 m; rows of lengths measured before and not
given again are kept in the CSV) the workflow runs a profilometer-only campaign whose
quarter-car track is that long and 0.5 m wide, at 1 mm, through the road import, the subsampling
to 5/10/15 mm, the metrics, the OpenCRG export, the figures and a quarter-car run at 5 km/h with
the standard tyre (the half and double tyres too on the 10 m road). Each job's wall time and peak
resident memory come from Snakemake's benchmark files. Writes
``results/benchmarks/long_road_benchmark.csv`` and the plot ``docs/figures/long_road_benchmark.png``
and prints the summary for docs/performance.md, with the largest peak memory of any processing
job against the 4 GB goal.
"""

from __future__ import annotations

import subprocess
import sys
import tempfile
from pathlib import Path

import pandas as pd
import yaml

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from tests.workflow_runs import REPO, SNAKEMAKE  # noqa: E402

GOAL_MB = 4096
TYRE_LENGTH_M = 10.0


def _config(length_m: float) -> dict:
    return {
        "campaign": {"qc_track": {"length_m": float(length_m), "width_m": 0.5},
                     "profilometer": {"sections": ["qc_track"]}, "stereo_rig": {"sections": []},
                     "wft": {"repeats": 0, "locked_repeats": 0}, "micro": {"enabled": False}},
        "road": {"source": "profilometer", "sections": ["qc_track"]},
        "vehicle": {"trailer_run": {"section": None},
                    "study": {"quarter_car_speeds_kmh": [5], "tyre_resolution_roads_mm": [1]}},
    }


def run_length(root: Path, length_m: float, tyres: list[str]) -> pd.DataFrame:
    work = root / f"L{length_m:g}"
    work.mkdir(parents=True)
    cfg = work / "long.yaml"
    cfg.write_text(yaml.safe_dump(_config(length_m)))
    targets = ["results/road/qc_track/road_1mm.crg", "results/figures/road_qc_track_1mm.png",
               *[f"results/road/qc_track/{k}_{r}mm.{e}" for r in (5, 10, 15)
                 for k, e in (("road", "crg"), ("metrics", "json"))],
               "results/road/qc_track/metrics_1mm.json",
               *[f"results/vehicle/quarter_car/1mm_5kmh_{t}/series.parquet" for t in tyres]]
    proc = subprocess.run([*SNAKEMAKE, "-d", str(work), "-j1", *targets, "--configfile", str(cfg)],
                          capture_output=True, text=True, cwd=work)
    if proc.returncode != 0:
        raise RuntimeError(f"{length_m} m failed:\n{proc.stderr[-3000:]}")
    rows = []
    for tsv in sorted((work / "results" / "benchmarks").rglob("*.tsv")):
        b = pd.read_csv(tsv, sep="\t").iloc[-1]
        rule = tsv.parent.name if tsv.parent.name != "benchmarks" else tsv.stem
        rows.append({"length_m": length_m, "rule": rule, "job": tsv.stem, "wall_s": float(b["s"]),
                     "max_rss_MB": float(b["max_rss"])})
    return pd.DataFrame(rows)


def plot(df: pd.DataFrame, path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, (at, am) = plt.subplots(1, 2, figsize=(11, 4.2), constrained_layout=True)
    std = df[~df["job"].str.contains("_half|_double")]
    for rule, g in std.groupby("rule"):
        g = g.groupby("length_m", as_index=False).agg(wall_s=("wall_s", "sum"), max_rss_MB=("max_rss_MB", "max"))
        at.loglog(g["length_m"], g["wall_s"], "o-", label=rule)
        am.loglog(g["length_m"], g["max_rss_MB"], "o-", label=rule)
    am.axhline(GOAL_MB, color="r", ls="--", lw=1, label="4 GB goal")
    at.set_xlabel("road length, m")
    at.set_ylabel("wall time per rule (sum of its jobs), s")
    am.set_xlabel("road length, m")
    am.set_ylabel("peak resident memory of the rule's largest job, MB")
    at.legend(fontsize=7)
    am.legend(fontsize=7)
    tyres = df[df["job"].str.startswith("quarter_car_1mm_5kmh_") & (df["length_m"] == TYRE_LENGTH_M)]
    if not tyres.empty:
        text = ", ".join(f"{j.rsplit('_', 1)[-1]} {s:.0f} s" for j, s in zip(tyres["job"], tyres["wall_s"]))
        at.set_title(f"{TYRE_LENGTH_M:g} m quarter-car run by tyre: {text}", fontsize=8)
    fig.suptitle("Long roads at 1 mm: road products and a 5 km/h quarter-car run (bench/long_road_bench.py)",
                 fontsize=9)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110)
    plt.close(fig)


def main(argv: list[str]) -> pd.DataFrame:
    lengths = [float(a) for a in argv] or [5.0, 10.0, 25.0, 50.0, 100.0]
    frames = []
    with tempfile.TemporaryDirectory(prefix="roadtex-long-") as d:
        for L in lengths:
            tyres = ["standard"] + (["half", "double"] if L == TYRE_LENGTH_M else [])
            frames.append(run_length(Path(d), L, tyres))
            print(f"{L:g} m done", flush=True)
    df = pd.concat(frames, ignore_index=True)
    out = REPO / "results" / "benchmarks" / "long_road_benchmark.csv"
    out.parent.mkdir(parents=True, exist_ok=True)
    if out.exists():
        # Lengths measured before and not re-run now keep their rows (the plot shows them all).
        old = pd.read_csv(out)
        df = pd.concat([old[~old["length_m"].isin(lengths)], df], ignore_index=True).sort_values(
            ["length_m", "rule", "job"], ignore_index=True)
    df.to_csv(out, index=False)
    plot(df, REPO / "docs" / "figures" / "long_road_benchmark.png")
    summary = df.pivot_table(index="rule", columns="length_m", values=["wall_s", "max_rss_MB"], aggfunc="max")
    print(summary.round(1).to_string())
    proc = df[df["rule"] != "generate_campaign"]
    worst = proc.loc[proc["max_rss_MB"].idxmax()]
    print(f"largest processing job: {worst['job']} at {worst['length_m']:g} m, {worst['max_rss_MB']:.0f} MB "
          f"({'within' if worst['max_rss_MB'] <= GOAL_MB else 'OVER'} the {GOAL_MB} MB goal)")
    return df


if __name__ == "__main__":
    main(sys.argv[1:])
