"""Rule validate_diagnosis (validation only): the diagnosis's named causes against the campaign's hidden effects."""

import json

import yaml

from roadtex.logs import log_to
from roadtex.tables.markdown import write_table
from roadtex.validation.diagnosis import score_diagnosis

TITLE = "Diagnosis against the measured world's hidden effects (generated campaign only)"
NOTE = ("One row per hidden effect of truth/effects.yaml (found, missed, not observable, not diagnosed, "
        "no candidate) and per named cause with nothing hidden behind it (false claim; re-fit: the baseline's mis-calibration; "
        "inherent: a difference the virtual world always has). true_value and found_value are the effect's "
        "main parameter as configured and as fitted (ramp profile: the fitted rms also holds the ramp model's "
        "own error). The diagnosis itself never reads truth.")

with log_to(snakemake.log[0]) as log:
    effects = yaml.safe_load(open(snakemake.input.effects))
    reports = {k: (json.load(open(snakemake.input[k])) if snakemake.input.get(k) else None)
               for k in ("macro", "micro")}
    table = score_diagnosis(effects, reports)
    for _, r in table.iterrows():
        log.info("%s %s %s: %s", r["stage"], r["effect"] or "", r["candidate"] or "", r["verdict"])
    write_table(table, snakemake.output.csv, snakemake.output.md, TITLE, NOTE)
