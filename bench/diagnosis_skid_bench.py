"""Skid-channel benchmark: the ramp plate's friction found from locked-wheel repeats, and nulls.

Usage (from the repository root)::

    .venv/bin/python bench/diagnosis_skid_bench.py [n_cases] [out_csv]

The trial site of bench/diagnosis_bench.py (the test config's short block; the
model is the block's true geometry) with the model's locked-wheel runs
(``trial_site(..., locked=True)``). Even cases hide nothing, odd ones a ramp
plate friction of 0.3-0.6; each case records its own four free-rolling and four
locked-wheel repeats (noise, tracks, start marks) and is diagnosed on Fz, Fy
and the skid channel. A *hit*: ``surface_friction[ramp_plate]`` named first on
``skid_mu``; a *false claim*: anything else accepted on any channel (in a null
case, anything). The parameter error is of mu.

Writes ``results/tables/diagnosis_skid_benchmark.csv`` (or ``out_csv``) and prints
the summary for docs/diagnosis.md.
"""

from __future__ import annotations

import copy
import sys
import time
from pathlib import Path

import numpy as np
import pandas as pd
import yaml

from roadtex.diagnosis.macro import SKID_CHANNEL
from roadtex.site.trials import merged_config, trial_site

REPO = Path(__file__).resolve().parents[1]
FRICTION = "surface_friction[ramp_plate]"


def draw_case(k: int) -> dict:
    rng = np.random.default_rng([20261213, 23, k])
    if k % 2 == 0:
        return {"case": k, "kind": "null", "effects": [], "mu": None}
    mu = float(rng.uniform(0.3, 0.6))
    return {"case": k, "kind": "ramp_friction", "effects": [{"name": "ramp_friction", "mu": mu}], "mu": mu}


def score(case: dict, report: dict) -> dict:
    accepted = {ch: [v for v in res["accepted"]] for ch, res in report["channels"].items()}
    skid = accepted[SKID_CHANNEL]
    hidden = {FRICTION} if case["mu"] is not None else set()
    claimed = {v["name"] for vs in accepted.values() for v in vs}
    row = {"case": case["case"], "kind": case["kind"], "true_mu": case["mu"],
           "accepted_skid": [v["name"] for v in skid], "accepted_fz": [v["name"] for v in accepted["fz_N"]],
           "accepted_fy": [v["name"] for v in accepted["fy_N"]], "false_claim": bool(claimed - hidden),
           "skid_before_pct": report["channels"][SKID_CHANNEL]["error_before_pct"],
           "skid_after_pct": report["channels"][SKID_CHANNEL]["error_after_pct"]}
    row["hit"] = bool(hidden) and bool(skid) and skid[0]["name"] == FRICTION
    found = [v for v in skid if v["name"] == FRICTION]
    row["found_mu"] = found[0]["physical"]["mu"] if found else float("nan")
    row["param_rel_error"] = (abs(row["found_mu"] - case["mu"]) / case["mu"]
                              if found and case["mu"] is not None else float("nan"))
    return row


def main(n_cases: int = 16, out: str = "results/tables/diagnosis_skid_benchmark.csv") -> pd.DataFrame:
    full = merged_config(yaml.safe_load((REPO / "config" / "config.yaml").read_text()),
                         yaml.safe_load((REPO / "config" / "test.yaml").read_text()))
    t0 = time.perf_counter()
    site = trial_site(copy.deepcopy(full["campaign"]), full["vehicle"], full["diagnosis"], seed=424242, locked=True)
    setup_s = time.perf_counter() - t0
    rows = []
    for k in range(n_cases):
        case = draw_case(k)
        t = time.perf_counter()
        free = site.measured(case["effects"], draw=k + 1)
        locked = site.measured(case["effects"], draw=k + 1, brake="locked")
        row = score(case, site.diagnose(free, locked=locked))
        row["wall_s"] = time.perf_counter() - t
        rows.append(row)
        print(f"case {k} {case['kind']}: skid {row['accepted_skid']} fz {row['accepted_fz']} fy {row['accepted_fy']} "
              f"mu {row['found_mu']:.3g} (true {case['mu']}) hit={row['hit']} false={row['false_claim']}",
              flush=True)
    df = pd.DataFrame(rows)
    for col in ("accepted_skid", "accepted_fz", "accepted_fy"):
        df[col] = df[col].map(lambda names: ",".join(names))
    Path(out).parent.mkdir(parents=True, exist_ok=True)
    df.to_csv(out, index=False, float_format="%.6g")
    fr = df[df["kind"] == "ramp_friction"]
    print(f"\nsetup {setup_s:.0f} s; {len(df)} cases, {df['wall_s'].mean():.1f} s each")
    print("| hidden | cases | hit rate | false-claim rate | mu error, median / max | "
          "skid held-out before -> after, median |")
    print("| --- | --- | --- | --- | --- | --- |")
    for kind, g in df.groupby("kind", sort=False):
        hit = f"{g['hit'].mean():.2f}" if kind != "null" else "-"
        err = (f"{g['param_rel_error'].median():.3g} / {g['param_rel_error'].max():.3g}" if kind != "null" else "-")
        print(f"| {kind} | {len(g)} | {hit} | {g['false_claim'].mean():.2f} | {err} | "
              f"{g['skid_before_pct'].median():.3g} -> {g['skid_after_pct'].median():.3g} % |")
    print(f"| all | {len(df)} | {fr['hit'].mean():.2f} | {df['false_claim'].mean():.2f} | | |")
    return df


if __name__ == "__main__":
    main(int(sys.argv[1]) if len(sys.argv) > 1 else 16,
         sys.argv[2] if len(sys.argv) > 2 else "results/tables/diagnosis_skid_benchmark.csv")
