"""Diagnosis benchmark: hit rate, false claims and parameter errors over seeded hidden-effect trials.

Usage (from the repository root)::

    .venv/bin/python bench/diagnosis_bench.py [n_cases] [out_csv]

Each case draws, from its own seed, one of: nothing (null), wavy ramps
(``ramp_unevenness``, 0.8-2.5 mm rms), a transducer gain on Fz (3-10 %, either
sign), a leak of Fz into Fy (1-4 %, either sign), a stiffer or softer tyre
(15-40 %), a ramp-plate friction change (0.3-0.6), wavy ramps with a gain, or a
belt 2.5-4 times as stiff in bending (``tyre_enveloping``), or an axle mode of 9-18 Hz
with a modal mass of 5-10 kg (``axle_mode``), or a tyre 0.7-1.5 mm out of round at wheel
order 1 and up to 0.4 mm at order 2 (``tyre_runout``), or ramps leaning 5-20 mm/m across either way
(``ramp_cross_slope``: its own site with the overturning moment diagnosed and the cross-slope
candidate on, judged on Mx); the axle mode and run-out towed at 15 km/h after a
3 m lead-in (their own site, with the study's axle-mode grid and run-out candidate, which
the 5 km/h site leaves out: at 5 km/h the block barely
excites a mode and a run-out mostly lifts the wheel). The measured world is the test config's
short block (roadtex/site/trials.py: the model is the block's true geometry,
so a null case differs from the model by noise, track and start only), four
repeats (two train, two judge). Per case the table records the truth, what the
diagnosis accepted on Fz and Fy, whether every detectable hidden effect is named
on its channel with a hidden cause first there (a *hit*), whether anything other
than the hidden causes was claimed (a *false claim*; in a null case, anything),
and the main parameter's relative error (of the departure from 1 for gains and
factors).

Writes ``results/tables/diagnosis_benchmark.csv`` (or ``out_csv``) and prints
the summary for docs/performance.md and docs/diagnosis.md. The ramp friction
change is below what free-rolling runs can see: its cases also record four
locked-wheel repeats (their own site, with the model's locked runs) and are
judged on the skid channel (``skid_mu``).
"""

from __future__ import annotations

import copy
import sys
import time
from pathlib import Path

import numpy as np
import pandas as pd
import yaml

from roadtex.site.trials import merged_config, trial_site

REPO = Path(__file__).resolve().parents[1]
KINDS = ("null", "ramp_unevenness", "wft_gain", "wft_crosstalk", "tyre_calibration", "ramp_friction",
         "ramp_unevenness+wft_gain", "tyre_enveloping", "axle_mode", "tyre_runout", "ramp_cross_slope")
#: Kinds towed at 15 km/h after a 3 m lead-in (their own site): at 5 km/h an axle mode is barely excited and a
#: run-out mostly lifts the wheel; over the short lead-in the wheel turns half a revolution.
FAST_KINDS = {"axle_mode", "tyre_runout"}
#: Kinds whose site also records four locked-wheel (skid) repeats and simulates the model's locked runs: free
#: rolling at 5 km/h cannot see a ramp-plate friction change, the skid channel can (bench/diagnosis_skid_bench.py
#: has its own sweep of it with nulls).
LOCKED_KINDS = {"ramp_friction"}
#: Kinds whose site also diagnoses the overturning moment with the cross-slope candidate on (the trials' default
#: channels, Fz and Fy, cannot fit a lean across).
ROLL_KINDS = {"ramp_cross_slope"}
ROLL_MACRO = {"channels": ["fz_N", "fy_N", "mx_N_m"], "cross_slope_surfaces": ["ramp_plate"]}
#: The candidate that names each effect, and whether the runs of its site can see it (tests pin both).
NAMES = {"ramp_unevenness": "segment_profile[ramp_plate]", "wft_gain": "sensor_gain",
         "wft_crosstalk": "crosstalk[fz_N]", "tyre_calibration": "baseline_refit",
         "ramp_friction": "surface_friction[ramp_plate]", "tyre_enveloping": "tyre_enveloping",
         "axle_mode": "axle_mode", "tyre_runout": "wheel_runout", "ramp_cross_slope": "segment_cross_slope[ramp_plate]"}
#: The channel each effect shows on.
CHANNEL = {"ramp_unevenness": "fz_N", "wft_gain": "fz_N", "wft_crosstalk": "fy_N", "tyre_calibration": "fz_N",
           "ramp_friction": "skid_mu", "tyre_enveloping": "fz_N", "axle_mode": "fz_N", "tyre_runout": "fz_N",
           "ramp_cross_slope": "mx_N_m"}
DETECTABLE = {"ramp_unevenness": True, "wft_gain": True, "wft_crosstalk": True, "tyre_calibration": True,
              "ramp_friction": True, "tyre_enveloping": True, "axle_mode": True, "tyre_runout": True,
              "ramp_cross_slope": True}




def draw_case(k: int) -> dict:
    rng = np.random.default_rng([20261213, k])
    kind = KINDS[k % len(KINDS)]
    effects, truth = [], {}
    if "ramp_unevenness" in kind:
        rms = float(rng.uniform(0.8, 2.5))
        effects.append({"name": "ramp_unevenness", "rms_mm": rms, "min_wavelength_mm": 120, "max_wavelength_mm": 500,
                        "shape_seed": k})
        truth["ramp_unevenness"] = rms
    if "wft_gain" in kind:
        gain = float(1 + rng.choice([-1, 1]) * rng.uniform(0.03, 0.10))
        effects.append({"name": "wft_gain", "channel": "fz_N", "gain": gain})
        truth["wft_gain"] = gain
    if kind == "wft_crosstalk":
        k_leak = float(rng.choice([-1, 1]) * rng.uniform(0.01, 0.04))
        effects.append({"name": "wft_crosstalk", "from": "fz_N", "to": "fy_N", "coefficient": k_leak})
        truth["wft_crosstalk"] = k_leak
    if kind == "tyre_calibration":
        f = float(1 + rng.choice([-1, 1]) * rng.uniform(0.15, 0.4))
        effects.append({"name": "tyre_calibration", "stiffness_factor": f})
        truth["tyre_calibration"] = f
    if kind == "ramp_friction":
        mu = float(rng.uniform(0.3, 0.6))
        effects.append({"name": "ramp_friction", "mu": mu})
        truth["ramp_friction"] = mu
    if kind == "tyre_enveloping":
        # Stiffer belts: at 5 km/h a softer one is under the repeats' noise (tests/test_diagnosis_trailer_effects.py).
        f = float(rng.uniform(2.5, 4.0))
        effects.append({"name": "tyre_enveloping", "bending_factor": f})
        truth["tyre_enveloping"] = f
    if kind == "axle_mode":
        f, m = float(rng.uniform(9.0, 18.0)), float(rng.uniform(5.0, 10.0))
        effects.append({"name": "axle_mode", "frequency_Hz": f, "mass_kg": m})
        truth["axle_mode"] = f
    if kind == "tyre_runout":
        a1, a2 = float(rng.uniform(0.7, 1.5)), float(rng.uniform(0.0, 0.4))
        effects.append({"name": "tyre_runout", "order1_mm": a1, "order2_mm": a2})
        truth["tyre_runout"] = a1
    if kind == "ramp_cross_slope":
        slope = float(rng.choice([-1, 1]) * rng.uniform(5.0, 20.0))
        effects.append({"name": "ramp_cross_slope", "slope_mm_per_m": slope})
        truth["ramp_cross_slope"] = slope
    return {"case": k, "kind": kind, "effects": effects, "truth": truth}


def _value(v):
    p = v["physical"]
    if v["name"] == "segment_profile[ramp_plate]":
        return p["rms_mm"]
    if v["name"] == "sensor_gain":
        return p["gain"]
    if v["name"] == "baseline_refit":
        return p["vertical_stiffness_N_per_m"]["factor"]
    if v["name"].startswith("surface_friction"):
        return p["mu"]
    if v["name"].startswith("crosstalk["):
        return p["coefficient"]
    if v["name"] == "tyre_enveloping":
        return p["factor"]
    if v["name"] == "axle_mode":
        return p["frequency_Hz"]
    if v["name"] == "wheel_runout":
        return p["order1_mm"]
    if v["name"].startswith("segment_cross_slope["):
        return p["mean_slope_mm_per_m"]
    return float("nan")


def _rel_error(name, got, true):
    # Gains and factors: error of the departure from 1; heights and mu: of the value.
    if name in ("wft_gain", "tyre_calibration"):
        return abs(got - true) / abs(true - 1)
    return abs(got - true) / abs(true)


def score(case: dict, report: dict) -> dict:
    accepted = {ch: [v["name"] for v in res["accepted"]] for ch, res in report["channels"].items()}
    hidden = {NAMES[e] for e in case["truth"]}
    claimed = {n for names in accepted.values() for n in names}
    row = {"case": case["case"], "kind": case["kind"], "truth": case["truth"], "accepted_fz": accepted["fz_N"],
           "accepted_fy": accepted["fy_N"], "accepted_mx": accepted.get("mx_N_m", []),
           "accepted_skid": accepted.get("skid_mu", []),
           "false_claim": bool(claimed - hidden),
           "heldout_before_pct": report["channels"]["fz_N"]["error_before_pct"],
           "heldout_after_pct": report["channels"]["fz_N"]["error_after_pct"]}
    detectable = [e for e in case["truth"] if DETECTABLE[e]]
    row["detectable"] = bool(detectable)
    # A hit: every detectable hidden effect is named on its channel, and the first cause named there is hidden.
    row["hit"] = bool(detectable) and all(
        NAMES[e] in accepted.get(CHANNEL[e], []) and accepted[CHANNEL[e]][0] in hidden for e in detectable)
    errs = []
    for e, true in case["truth"].items():
        found = [v for ch in ("fz_N", "fy_N", "mx_N_m", "skid_mu")
                 for v in report["channels"].get(ch, {}).get("accepted", [])
                 if v["name"] == NAMES[e]]
        if found:
            errs.append(_rel_error(e, _value(found[0]), true))
            row[f"{e}_found"] = _value(found[0])
    row["max_param_rel_error"] = max(errs) if errs else float("nan")
    return row


def main(n_cases: int = 88, out: str = "results/tables/diagnosis_benchmark.csv") -> pd.DataFrame:
    full = merged_config(yaml.safe_load((REPO / "config" / "config.yaml").read_text()),
                  yaml.safe_load((REPO / "config" / "test.yaml").read_text()))
    camp = copy.deepcopy(full["campaign"])
    camp15 = copy.deepcopy(camp)
    camp15["wft"]["speed_kmh"], camp15["wft"]["start_x_m"] = 15.0, -3.0
    study = yaml.safe_load((REPO / "config" / "config.yaml").read_text())["diagnosis"]["macro"]
    # Each kind's site, built the first time a case needs it.
    factories = {
        "default": lambda: trial_site(camp, full["vehicle"], full["diagnosis"], seed=424242),
        "fast": lambda: trial_site(camp15, full["vehicle"], full["diagnosis"], seed=424242,
                                   macro={k2: v for k2, v in study.items() if k2.startswith(("axle_mode_", "runout_"))}),
        "locked": lambda: trial_site(camp, full["vehicle"], full["diagnosis"], seed=424242, locked=True),
        "roll": lambda: trial_site(camp, full["vehicle"], full["diagnosis"], seed=424242, macro=ROLL_MACRO),
    }
    sites = {}
    setup_s = 0.0
    rows = []
    for k in range(n_cases):
        case = draw_case(k)
        kind = case["kind"]
        which = ("fast" if kind in FAST_KINDS else "locked" if kind in LOCKED_KINDS else "roll" if kind in ROLL_KINDS
                 else "default")
        if which not in sites:
            t0 = time.perf_counter()
            sites[which] = factories[which]()
            setup_s += time.perf_counter() - t0
        here = sites[which]
        # Each case has its own repeats (noise, tracks, start marks) over the same block.
        t = time.perf_counter()
        skid = (here.measured(case["effects"], draw=k + 1, brake="locked") if case["kind"] in LOCKED_KINDS
                else None)
        rep = here.diagnose(here.measured(case["effects"], draw=k + 1), locked=skid)
        row = score(case, rep)
        row["wall_s"] = time.perf_counter() - t
        rows.append(row)
        print(f"case {k} {case['kind']}: fz {row['accepted_fz']} fy {row['accepted_fy']} mx {row['accepted_mx']} "
              f"skid {row['accepted_skid']} "
              f"hit={row['hit']} "
              f"false={row['false_claim']} err={row['max_param_rel_error']:.3g}", flush=True)
    df = pd.DataFrame(rows)
    df["truth"] = df["truth"].map(str)
    Path(out).parent.mkdir(parents=True, exist_ok=True)
    df.to_csv(out, index=False, float_format="%.6g")
    det = df[df["detectable"]]
    print(f"\nsetup {setup_s:.0f} s; {len(df)} cases, {df['wall_s'].mean():.1f} s each")
    print("| kind | cases | hit rate | false-claim rate | median param error | max param error |")
    print("| --- | --- | --- | --- | --- | --- |")
    for kind, g in df.groupby("kind", sort=False):
        hit = (f"{g['hit'].mean():.2f}" if g["detectable"].any()
               else "n/a (nothing hidden)" if kind == "null" else "n/a (below the noise floor)")
        print(f"| {kind} | {len(g)} | {hit} | {g['false_claim'].mean():.2f} | "
              f"{g['max_param_rel_error'].median():.3g} | {g['max_param_rel_error'].max():.3g} |")
    print(f"| all detectable | {len(det)} | {det['hit'].mean():.2f} | {df['false_claim'].mean():.2f} (all cases) | "
          f"{det['max_param_rel_error'].median():.3g} | {det['max_param_rel_error'].max():.3g} |")
    return df


if __name__ == "__main__":
    main(int(sys.argv[1]) if len(sys.argv) > 1 else 88,
         sys.argv[2] if len(sys.argv) > 2 else "results/tables/diagnosis_benchmark.csv")
