"""Micro diagnosis benchmark: hit rate, false claims and parameter errors over seeded hidden bench effects.

Usage (from the repository root)::

    .venv/bin/python bench/diagnosis_micro_bench.py [n_cases] [out_csv]

Each case draws, from its own seed, one of: nothing (null); adhesion (mu
0.05-0.3, peak 10^-3.5 to 10^-2.5 m/s); cold rubber with adhesion (deficit
8-15 K over 25-60 mm, adhesion 0.1-0.3); cold rubber alone (the same
deficits); a glass transition 10-20 K above the model's; a tilted block
(edge drop ``CONTACT_EDGE_DROP_MM``) and its null. The bench is the paving
trial of roadtex/site/micro_trials.py (two displacements, eight speeds, 0.1 mm
true surface; the model is the world's own friction table at the after
frame's temperature), alternate speeds fit and judge; the tilted-block cases
run on the contact trial (the concrete line at ``CONTACT_DISPLACEMENTS_M``
and twelve speeds, the model's pressure the measured load over the aligned
contact as the study's estimate takes it, :func:`contact_trial`). A *hit*: every
detectable hidden cause named, a hidden one first; a *false claim*: a named
cause that was not hidden (the baseline re-fit, mis-calibration, is not a
named cause; in a null case it measures the model's own small error); an
*inherent claim*: a named cause the bench always has (the tread heats along
every run while the model takes the after frame's temperature, so a warm-up
is there without a cold start; roadtex.validation.diagnosis.INHERENT). Cold
rubber alone and a Tg error at one room temperature are not detectable on
this bench (tests/test_diagnosis_micro_bench.py says why): their cases count
only for false claims. The main parameter's relative error: the warm-up
length, the mean adhesion term the sliding contact saw, or the size of the
edge drop.

Writes ``results/tables/diagnosis_micro_benchmark.csv`` (or ``out_csv``) and
prints the summary for docs/diagnosis.md and docs/performance.md.
"""

from __future__ import annotations

import sys
import time
from pathlib import Path

import numpy as np
import pandas as pd
import yaml

from roadtex.diagnosis.micro import run_micro_diagnosis
from roadtex.site.instruments import force_table as ft
from roadtex.site.instruments.laser_scanner import ScanTargetsSpec
from roadtex.site.micro_trials import TRIAL_DIAGNOSIS, MicroTrial
from roadtex.site.sections import build_site
from roadtex.validation.diagnosis import INHERENT

REPO = Path(__file__).resolve().parents[1]
SPEEDS = (2.0, 3.0, 4.0, 6.0, 8.0, 10.0, 12.0, 12.5)
KINDS = ("null", "adhesion", "rubber_warmup+adhesion", "rubber_warmup", "rubber_tg", "partial_contact",
         "contact_null")
NAMED = ("flash_temperature", "rubber_warmup", "adhesion", "fine_texture", "partial_contact")
#: The candidate naming each effect.
NAMES = {"adhesion": "adhesion", "rubber_warmup": "rubber_warmup", "rubber_tg": "flash_temperature",
         "partial_contact": "partial_contact"}
#: The causes this bench can see in each kind of case (cold rubber alone and a Tg error cannot).
DETECTABLE = {"null": set(), "adhesion": {"adhesion"}, "rubber_warmup+adhesion": {"adhesion", "rubber_warmup"},
              "rubber_warmup": set(), "rubber_tg": set(), "partial_contact": {"partial_contact"},
              "contact_null": set()}
#: The tilted block's trial and draw (tests/test_diagnosis_micro_bench.py says why these).
CONTACT_SPEEDS = tuple(float(v) for v in range(1, 13))
CONTACT_DISPLACEMENTS_M = (1e-3, 2e-3, 3e-3)
CONTACT_EDGE_DROP_MM = (3.5, 4.5)
CONTACT_DIAGNOSIS = {**TRIAL_DIAGNOSIS, "partial_contact": {**TRIAL_DIAGNOSIS["partial_contact"],
                                                            "max_pressure_factor": 2.5,
                                                            "pressure_step_decades": 0.2}}


def draw_case(k: int, model_tg_C: float) -> dict:
    rng = np.random.default_rng([20261213, 11, k])
    kind = KINDS[k % len(KINDS)]
    effects = []
    if "rubber_warmup" in kind:
        effects.append({"name": "rubber_warmup", "deficit_K": float(rng.uniform(8, 15)),
                        "length_mm": float(rng.uniform(25, 60))})
    if "adhesion" in kind:
        lo = 0.1 if "rubber_warmup" in kind else 0.05
        effects.append({"name": "adhesion", "mu": float(rng.uniform(lo, 0.3)),
                        "log10_peak_speed_m_s": float(rng.uniform(-3.5, -2.5))})
    if kind == "rubber_tg":
        effects.append({"name": "rubber_tg", "tg_C": model_tg_C + float(rng.uniform(10, 20))})
    if kind == "partial_contact":
        # Either edge: the friction residual tells the size, the force table's centre of pressure the edge.
        effects.append({"name": "partial_contact", "edge_drop_mm": float(rng.choice([-1.0, 1.0])
                                                                         * rng.uniform(*CONTACT_EDGE_DROP_MM))})
    return {"case": k, "kind": kind, "effects": effects, "seed": int(rng.integers(1 << 31))}


def contact_trial(site, spec: ft.DragTestSpec) -> MicroTrial:
    """The concrete drag line at 1, 2 and 3 mm and twelve speeds: a tilt shows at the small displacements."""
    line = ft.drag_lines(site, spec)["concrete"]
    return MicroTrial(site[line.section], line, spec, CONTACT_DISPLACEMENTS_M, CONTACT_SPEEDS)


def run_case(trial: MicroTrial, case: dict, contact: MicroTrial | None = None) -> dict:
    t0 = time.perf_counter()
    if case["kind"] in ("partial_contact", "contact_null"):
        trial, cfg, speeds = contact, CONTACT_DIAGNOSIS, CONTACT_SPEEDS
        records, truth = trial.run(case["effects"], case["seed"], contact_cfg=cfg)
    else:
        cfg, speeds = TRIAL_DIAGNOSIS, SPEEDS
        records, truth = trial.run(case["effects"], case["seed"])
    report, _ = run_micro_diagnosis(records, cfg, trial.model, z=2.33, min_gain_pct=0.2, max_causes=4)
    accepted = [v["name"] for v in report["accepted"]]
    named = [n for n in accepted if n in NAMED]
    hidden = {NAMES[e["name"]] for e in case["effects"]}
    detectable = DETECTABLE[case["kind"]]
    row = {"case": case["case"], "kind": case["kind"], "truth": repr(case["effects"]), "accepted": ",".join(accepted),
           "detectable": bool(detectable),
           "hit": bool(detectable) and detectable <= set(named) and named[0] in hidden,
           # The tread heats along every run while the model takes one temperature: a warm-up is always there.
           "false_claim": bool(set(named) - hidden - set(INHERENT)),
           "inherent_claim": bool((set(named) - hidden) & set(INHERENT)),
           "heldout_before_pct": report["error_before_pct"], "heldout_after_pct": report["error_after_pct"]}
    errors = []
    for v in report["accepted"]:
        if v["name"] == "rubber_warmup":
            true = next((e["length_mm"] for e in case["effects"] if e["name"] == "rubber_warmup"), float("nan"))
            row["warmup_length_mm"] = v["params"]["warmup_length_mm"]
            errors.append(abs(v["params"]["warmup_length_mm"] / true - 1.0))
        if v["name"] == "partial_contact":
            true = next(e["edge_drop_mm"] for e in case["effects"] if e["name"] == "partial_contact") \
                if case["kind"] == "partial_contact" else float("nan")
            if not v["params"].get("sign_from"):  # size only
                true = abs(true)
            row["edge_drop_mm"] = v["params"]["edge_drop_mm"]
            errors.append(abs(v["params"]["edge_drop_mm"] / true - 1.0))
        if v["name"] == "adhesion":
            train = set(speeds[::2])
            seen = float(np.mean([a for (d, s), a in truth["adhesion"].items() if s in train]))
            row["mean_adhesion_mu"] = v["params"]["mean_adhesion_mu"]
            row["true_mean_adhesion_mu"] = seen
            if seen > 0:
                errors.append(abs(v["params"]["mean_adhesion_mu"] / seen - 1.0))
    row["max_param_rel_error"] = max((e for e in errors if np.isfinite(e)), default=float("nan"))
    row["wall_s"] = time.perf_counter() - t0
    return row


def main(n_cases: int = 56, out: str | None = None) -> pd.DataFrame:
    cfg = yaml.safe_load((REPO / "config" / "config.yaml").read_text())
    site = build_site(cfg["campaign"], cfg["seed"])
    spec = ft.DragTestSpec(true_step_m=0.1e-3, scan_targets=ScanTargetsSpec())
    line = ft.drag_lines(site, spec)["paving"]
    trial = MicroTrial(site[line.section], line, spec, (2e-3, 3e-3), SPEEDS)
    contact = contact_trial(site, spec)
    rows = []
    for k in range(n_cases):
        rows.append(run_case(trial, draw_case(k, spec.rubber_Tg_C), contact))
        r = rows[-1]
        print(f"{k:3d} {r['kind']:24s} accepted [{r['accepted']}] hit {r['hit']} false {r['false_claim']} "
              f"({r['wall_s']:.1f} s)", flush=True)
    df = pd.DataFrame(rows)
    path = Path(out) if out else REPO / "results" / "tables" / "diagnosis_micro_benchmark.csv"
    path.parent.mkdir(parents=True, exist_ok=True)
    df.to_csv(path, index=False)
    det = df[df["detectable"]]
    nulls = df[df["kind"].isin(["null", "contact_null"])]
    print(f"\nhit rate {det['hit'].mean():.2f} over {len(det)} detectable cases; false claims "
          f"{int(df['false_claim'].sum())} of {len(df)}; inherent claims {int(df['inherent_claim'].sum())}; "
          f"nulls with a false claim {int(nulls['false_claim'].sum())} of {len(nulls)}")
    for kind, g in df.groupby("kind"):
        print(f"  {kind:24s} n {len(g):2d} hits {int(g['hit'].sum()):2d} false {int(g['false_claim'].sum()):2d} "
              f"param error median {g['max_param_rel_error'].median():.2f} max {g['max_param_rel_error'].max():.2f}")
    print(f"wall: {df['wall_s'].sum():.0f} s")
    return df


if __name__ == "__main__":
    main(int(sys.argv[1]) if len(sys.argv) > 1 else 56, sys.argv[2] if len(sys.argv) > 2 else None)
