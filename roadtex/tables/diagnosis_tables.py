"""Tables of the diagnosis reports (docs/diagnosis.md)."""

from __future__ import annotations

from collections.abc import Mapping

import pandas as pd

__all__ = ["MACRO_NOTE", "MACRO_TITLE", "MICRO_NOTE", "MICRO_TITLE", "macro_table", "micro_extended_columns",
           "micro_table"]

MACRO_TITLE = "Diagnosis of the measured trailer wheel forces: every candidate of every round"
MACRO_NOTE = (
    "Each round fits every candidate on the training repeats and scores it on the held-out ones: "
    "mean_gain_pct is the mean over held-out repeats of the Eq. 22 error before minus after (percentage "
    "points), gain_se_pct its standard error across those repeats (the noise floor). A candidate passes when "
    "the gain exceeds min_gain_pct and significance_z standard errors and beats the baseline re-fit of the "
    "tyre (mis-calibration); the best passing one is accepted and the search repeats. Region errors are "
    "inside the candidate's surface. reach_pct is the largest mean change of the held-out errors the "
    "candidate makes at the edges of its credible range: under min_gain_pct these runs cannot show the "
    "cause whatever its size. main_parameter is the cause's physical parameter: tyre factors, a "
    "friction coefficient, the rms height of the fitted ramp profile (mm), the rms over the ramps of their "
    "fitted cross slope (mm per m, each segment's in the label), a sensor gain, a cross-talk "
    "coefficient, the belt's bending-stiffness factor (enveloping), an axle mode's frequency or the order-1 "
    "run-out (mm); value_se is its "
    "least-squares standard error inflated for the correlation of residual and regressor along the run "
    "(Bartlett). The after-errors are "
    "linearised (sensitivity runs); Table 4's extended columns re-simulate. The held-out repeats were not "
    "fitted on, but they also decided which causes to accept: a fresh repeat is the unbiased check. Channel "
    "skid_mu (campaigns with locked-wheel runs): the measured wheel's -Fx/Fz of the locked repeats against "
    "the model's locked run, its candidates the friction per surface with the tyre re-fit as the bar."
)


def _main(name: str, phys: Mapping) -> tuple[str, float | None, float | None]:
    if not phys:
        return "", None, None
    if name == "baseline_refit":
        # Every re-fitted parameter in one cell, stiffness first (the value column takes the first).
        keys = sorted(phys, key=lambda k: (k != "vertical_stiffness_N_per_m", k))
        label = "; ".join(f"{k} factor {phys[k]['factor']:.3g} +- {phys[k]['factor_se']:.2g}" for k in keys)
        return label, phys[keys[0]]["factor"], phys[keys[0]]["factor_se"]
    if name.startswith("surface_friction["):
        return "mu", phys["mu"], phys["mu_se"]
    if name.startswith("segment_profile["):
        return "rms_mm", phys["rms_mm"], None
    if name.startswith("segment_cross_slope["):
        se = phys["slopes_se_mm_per_m"]
        each = ", ".join(f"{k} {v:.3g} +- {se[k]:.2g}" for k, v in phys["slopes_mm_per_m"].items())
        return f"rms_mm_per_m (cross slope: {each})", phys["rms_mm_per_m"], None
    if name == "sensor_gain":
        return "gain", phys["gain"], phys["gain_se"]
    if name.startswith("crosstalk["):
        return "coefficient", phys["coefficient"], phys["coefficient_se"]
    if name == "tyre_enveloping":
        return f"{phys['parameter']} factor", phys["factor"], phys["factor_se"]
    if name == "axle_mode":
        return (f"frequency_Hz (modal mass {phys['mass_kg']:.3g} +- {phys['mass_kg_se']:.2g} kg)",
                phys["frequency_Hz"], None)
    if name == "wheel_runout":
        return "order1_mm", phys.get("order1_mm"), phys.get("order1_mm_se")
    return "", None, None


def macro_table(report: Mapping) -> pd.DataFrame:
    """One row per channel, round and candidate of a macro diagnosis report."""
    rows = []
    for channel, res in report["channels"].items():
        accepted = {(v["round"], v["name"]) for v in res["accepted"]}
        for v in res["rounds"]:
            label, value, se = _main(v["name"], v.get("physical") or {})
            rows.append({
                "channel": channel, "round": v["round"], "candidate": v["name"],
                "accepted": (v["round"], v["name"]) in accepted, "passed": v["passed"],
                "mean_gain_pct": v["mean_gain_pct"], "gain_se_pct": v["gain_se_pct"],
                "heldout_before_pct": v["error_before_pct"], "heldout_after_pct": v["error_after_pct"],
                "region_before_pct": v["region_error_before_pct"], "region_after_pct": v["region_error_after_pct"],
                "reach_pct": v.get("reach_pct"), "main_parameter": label, "value": value, "value_se": se, "reason": v["reason"],
            })
    return pd.DataFrame(rows)


MICRO_TITLE = "Diagnosis of the drag tests' friction against the estimate: every candidate of every round"
MICRO_NOTE = (
    "Cases are the drag runs (surface, displacement, speed), the run's mu in 1 mm bins against the "
    "estimate on the same positions; candidates are fitted on the training speeds and scored on the "
    "held-out ones (mean_gain_pct: mean over held-out runs of the Eq. 22 error before minus after, "
    "gain_se_pct its standard error across them). The baseline re-fit scales the rubber's loss and changes "
    "its log-log slope (mis-calibration of a loss taken from the loop's damping); flash_temperature fits the WLF glass transition, "
    "rubber_warmup the sliding distance over which the tread warms from the before frame's temperature to "
    "the after frame's, adhesion a Grosch-like term over the reduced speed, fine_texture the shortest "
    "wavelength the window spectra are continued to below the laser's resolution (with the surface's tail), "
    "partial_contact the edge "
    "drop of a block tilted on the force table (the load on less than the imprint's area). Candidates are evaluated "
    "exactly from each run's table of estimates at shifted master curves, not linearised. value_se is the "
    "least-squares standard error (from the curvature of the training sum of squares for grid fits), "
    "inflated for the residual's correlation along the run. Region errors are inside the first "
    "start_region_mm of each run. reach_pct: the largest mean change of the held-out errors at the edges "
    "of the candidate's searched range (under min_gain_pct these runs cannot show it)."
)

_MICRO_MAIN = {"baseline_refit": "loss_scale", "flash_temperature": "tg_C", "rubber_warmup": "warmup_length_mm",
               "adhesion": "adhesion_mu", "fine_texture": "lambda_min_mm", "partial_contact": "edge_drop_mm"}


def micro_table(report: Mapping) -> pd.DataFrame:
    """One row per round and candidate of a micro diagnosis report."""
    accepted = {(v["round"], v["name"]) for v in report["accepted"]}
    rows = []
    for v in report["rounds"]:
        key = _MICRO_MAIN.get(v["name"], "")
        params = v.get("params") or {}
        rows.append({
            "round": v["round"], "candidate": v["name"], "accepted": (v["round"], v["name"]) in accepted,
            "passed": v["passed"], "mean_gain_pct": v["mean_gain_pct"], "gain_se_pct": v["gain_se_pct"],
            "heldout_before_pct": v["error_before_pct"], "heldout_after_pct": v["error_after_pct"],
            "region_before_pct": v["region_error_before_pct"], "region_after_pct": v["region_error_after_pct"],
            "reach_pct": v.get("reach_pct"), "main_parameter": key, "value": params.get(key), "value_se": params.get(f"{key}_se"),
            "reason": v["reason"],
        })
    return pd.DataFrame(rows)


def micro_extended_columns(tables: Mapping, extended: pd.DataFrame, experiments: Mapping, layout: Mapping,
                           model: str) -> dict:
    """Tables 6 and 8 with the micro diagnosis's model beside the study's, before and after its extension.

    Each displacement gains ``disp{d}_diagnosed_pct`` (the diagnosed
    estimate, ``model``, as estimated) and ``disp{d}_extended_pct`` (with the
    diagnosis's accepted causes), both Eq. 22 against the table's own
    reference on the same positions, and the table a ``diagnosis_heldout``
    column (True where the speed was held out of the diagnosis's fits; the
    other rows' extended errors were fitted on). ``tables``:
    ``name -> (DataFrame, title, notes)`` of
    :func:`roadtex.friction.study.study_tables`.
    """
    from roadtex.friction.study import friction_tables

    est = {}
    for (s, d, v), g in extended.groupby(["surface", "displacement_mm", "speed_m_min"]):
        est[(s, float(d), float(v), float(layout["native_mm"][s]))] = g[["x_m", "mu_baseline", "mu_extended"]] \
            .reset_index(drop=True)
    heldout = {(s, float(v)): not bool(t) for (s, v), t in
               extended.groupby(["surface", "speed_m_min"])["training"].first().items()}
    plain = {**layout, "resolution_displacement_mm": float("nan")}
    built = {kind: friction_tables(est, experiments, plain, f"mu_{kind}") for kind in ("baseline", "extended")}
    out = dict(tables)
    for name in built["extended"]:
        if not name.endswith("_displacement") or name not in tables:
            continue
        surface = name.split("_")[1]
        df, title, notes = tables[name]
        df = df.copy()
        for kind, label in (("baseline", "diagnosed"), ("extended", "extended")):
            df_k = built[kind][name][0]
            for col in [c for c in df_k.columns if c.endswith("_estimation_pct")]:
                df[col.replace("_estimation_pct", f"_{label}_pct")] = df_k[col].to_numpy()
        df["diagnosis_heldout"] = [heldout.get((surface, float(v)), False) for v in df["velocity_m_per_min"]]
        notes += (f" disp<d>_diagnosed_pct: the micro diagnosis's model ({model}) as estimated; "
                  "disp<d>_extended_pct: the same extended by the diagnosis's accepted causes "
                  "(results/diagnosis/micro.json), both against the same reference; rows with "
                  "diagnosis_heldout False were the diagnosis's training speeds.")
        out[name] = (df, title, notes)
    return out
