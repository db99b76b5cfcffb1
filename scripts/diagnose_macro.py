"""Rule diagnose_macro: named causes of the measured trailer wheel forces (docs/diagnosis.md)."""

import json

import pandas as pd

from roadtex.atomic import write_atomic
from roadtex.diagnosis.macro import report_json, run_macro_diagnosis
from roadtex.logs import log_to
from roadtex.tables.diagnosis_tables import MACRO_NOTE, MACRO_TITLE, macro_table
from roadtex.tables.markdown import write_table


def _run(series_file, meta_file):
    with open(meta_file) as fh:
        return pd.read_parquet(series_file), json.load(fh)


with log_to(snakemake.log[0]) as log:
    p = snakemake.params
    inp = snakemake.input
    baseline = _run(*inp.baseline)
    measured = [_run(inp.measured[k], inp.measured[k + 1]) for k in range(0, len(inp.measured), 2)]
    sens = {}
    for k in range(0, len(inp.sensitivities), 2):
        name = inp.sensitivities[k].split("/")[-2]
        sens[name] = pd.read_parquet(inp.sensitivities[k])
    report = run_macro_diagnosis(measured, baseline, sens, baseline[1]["segments"], p.macro, p.comparison,
                                 z=p.z, min_gain_pct=p.min_gain_pct, max_causes=p.max_causes)
    report["baseline"] = inp.baseline[0]
    for ch, r in report["channels"].items():
        log.info("%s: %.2f %% -> %.2f %% held out; accepted %s", ch, r["error_before_pct"], r["error_after_pct"],
                 [v["name"] for v in r["accepted"]])
    table = macro_table(report)
    text = report_json(report)
    write_atomic(snakemake.output.report, lambda fh: fh.write(text), binary=False)
    write_table(table, snakemake.output.csv, snakemake.output.md, MACRO_TITLE, MACRO_NOTE)
