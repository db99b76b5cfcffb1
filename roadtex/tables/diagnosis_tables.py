"""Tables of the diagnosis reports (docs/diagnosis.md)."""

from __future__ import annotations

from collections.abc import Mapping

import pandas as pd

__all__ = ["MACRO_NOTE", "MACRO_TITLE", "macro_table"]

MACRO_TITLE = "Diagnosis of the measured trailer wheel forces: every candidate of every round"
MACRO_NOTE = (
    "Each round fits every candidate on the training repeats and scores it on the held-out ones: "
    "mean_gain_pct is the mean over held-out repeats of the Eq. 22 error before minus after (percentage "
    "points), gain_se_pct its standard error across those repeats (the noise floor). A candidate passes when "
    "the gain exceeds min_gain_pct and significance_z standard errors and beats the baseline re-fit of the "
    "tyre (mis-calibration); the best passing one is accepted and the search repeats. Region errors are "
    "inside the candidate's surface. main_parameter is the cause's physical parameter: tyre factors, a "
    "friction coefficient, the rms height of the fitted ramp profile (mm) or a sensor gain; value_se is its "
    "least-squares standard error inflated for the correlation of residual and regressor along the run "
    "(Bartlett). The after-errors are "
    "linearised (sensitivity runs); Table 4's extended columns re-simulate. The held-out repeats were not "
    "fitted on, but they also decided which causes to accept: a fresh repeat is the unbiased check."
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
    if name == "sensor_gain":
        return "gain", phys["gain"], phys["gain_se"]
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
                "main_parameter": label, "value": value, "value_se": se, "reason": v["reason"],
            })
    return pd.DataFrame(rows)
