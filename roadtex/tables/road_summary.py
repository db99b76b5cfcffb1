"""The road summary table: one row per road (section) and resolution."""

from __future__ import annotations

import pandas as pd

from roadtex.tables.records import read_json_records

COLUMNS = {
    "section": "section",
    "dx_mm": "dx_mm",
    "subsample_method": "subsample_method",
    "nx": "nx",
    "ny": "ny",
    "missing_fraction": "missing_fraction",
    "modelled_fraction": "modelled_fraction",
    "rms_height_mm": "rms_height_mm",
    "gd0_m3": "gd0_m3",
    "iso_class": "iso_class",
    "waviness": "waviness",
    "iri_mean_m_per_km": "iri_m_per_km",
}


def read_metrics(paths) -> list[dict]:
    """Load metrics JSON files written by the road_metrics rule."""
    return read_json_records(paths, COLUMNS, "road metrics")


def road_summary(metrics: list[dict]) -> pd.DataFrame:
    """Table with units in the column names, sorted by section and resolution."""
    df = pd.DataFrame([{new: m[old] for old, new in COLUMNS.items()} for m in metrics])
    return df.sort_values(["section", "dx_mm"], kind="stable").reset_index(drop=True)
