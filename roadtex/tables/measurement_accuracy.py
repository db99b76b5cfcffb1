"""The stereo measurement accuracy table: one row per section, figures against their targets."""

from __future__ import annotations

import pandas as pd

from roadtex.tables.records import read_json_records

COLUMNS = ["rms_stereo_px", "focal_error_pct", "baseline_error_pct", "stone_rms_error_mm", "stone_p90_abs_error_mm",
           "stone_rms_error_global_alignment_mm", "alignment_yaw_deg", "stone_coverage", "psd_max_deviation",
           "psd_max_deviation_filled_grid", "drift_end_mm", "travelled_m", "modelled_fraction", "missing_fraction"]


def read_validations(paths) -> list[dict]:
    return read_json_records(paths, ["section", *COLUMNS, "targets", "pass"], "stereo validation")


def measurement_accuracy(validations: list[dict]) -> pd.DataFrame:
    """Rows per section with each figure, its target and whether it is met (``pass_*`` columns)."""
    rows = []
    for v in validations:
        row = {"section": v["section"], **{k: v[k] for k in COLUMNS}}
        for k, target in v["targets"].items():
            row[f"target_{k}"] = target
            row[f"pass_{k}"] = bool(v["pass"][k])
        rows.append(row)
    return pd.DataFrame(rows).sort_values("section").reset_index(drop=True)
