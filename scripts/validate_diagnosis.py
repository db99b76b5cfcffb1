"""Rule validate_diagnosis (validation only): the diagnosis's named causes against the campaign's hidden effects."""

import json

import yaml

from roadtex.logs import log_to
from roadtex.tables.markdown import write_table
from roadtex.validation.diagnosis import road_differences, score_diagnosis
from roadtex.vehicle.tyre import TyreParams

TITLE = "Diagnosis against the measured world's hidden effects (generated campaign only)"
NOTE = ("One row per hidden effect of truth/effects.yaml (found, missed, not observable, not diagnosed, "
        "no candidate) and per named cause with nothing hidden behind it (false claim; re-fit: the baseline's mis-calibration; "
        "inherent: a difference the virtual world always has). true_value and found_value are the effect's "
        "main parameter as configured and as fitted (ramp profile: the fitted rms also holds the ramp model's "
        "own error; ramp cross slope: the rms over the ramps of the lean the road's modelled ramps lack against "
        "the true ones, measured from the truth, plus any configured lean). The diagnosis itself never reads truth.")

with log_to(snakemake.log[0]) as log:
    inp = snakemake.input
    effects = yaml.safe_load(open(inp.effects))
    reports = {k: (json.load(open(inp[k])) if inp.get(k) else None) for k in ("macro", "micro")}
    road = None
    if reports["macro"] and reports["macro"].get("cross_slope_channel"):
        p = snakemake.params
        # Over the tread's width about the track: what the tyre stands on.
        tread = TyreParams.from_config({**p.tyre, "resolution": p.tyre_resolution}).tread_width_m
        road = road_differences(inp.truth_surface, inp.road_grid, inp.baseline_meta, reports["macro"],
                                p.cross_slope_surfaces, 0.5 * tread)
        log.info("the road's modelled ramps lack a cross slope of %s mm/m", road["ramp_cross_slope"])
    table = score_diagnosis(effects, reports, road)
    for _, r in table.iterrows():
        log.info("%s %s %s: %s", r["stage"], r["effect"] or "", r["candidate"] or "", r["verdict"])
    write_table(table, snakemake.output.csv, snakemake.output.md, TITLE, NOTE)
