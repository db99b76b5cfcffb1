"""Rule diagnose_macro: named causes of the measured trailer wheel forces (docs/diagnosis.md)."""

from roadtex.atomic import write_atomic
from roadtex.diagnosis.macro import read_skid, report_json, run_macro_diagnosis
from roadtex.logs import log_to
from roadtex.tables.diagnosis_tables import MACRO_NOTE, MACRO_TITLE, macro_table
from roadtex.tables.markdown import write_table
from roadtex.tables.vehicle_tables import load_run, run_folders

with log_to(snakemake.log[0]) as log:
    p = snakemake.params
    inp = snakemake.input
    baseline = load_run(*inp.baseline)
    measured = [load_run(s, m) for s, m in run_folders(inp.measured)]
    # A sensitivity run's folder is named for what it perturbs.
    sens = {s.parent.name: load_run(s, m)[0] for s, m in run_folders(inp.sensitivities)}
    skid = read_skid(inp.skid_runs, inp.skid_measured)
    report = run_macro_diagnosis(measured, baseline, sens, baseline[1]["segments"], p.macro, p.comparison,
                                 z=p.z, min_gain_pct=p.min_gain_pct, max_causes=p.max_causes, skid=skid)
    report["baseline"] = inp.baseline[0]
    for ch, r in report["channels"].items():
        log.info("%s: %.2f %% -> %.2f %% held out; accepted %s", ch, r["error_before_pct"], r["error_after_pct"],
                 [v["name"] for v in r["accepted"]])
    text = report_json(report)
    write_atomic(snakemake.output.report, lambda fh: fh.write(text), binary=False)
    write_table(macro_table(report), snakemake.output.csv, snakemake.output.md, MACRO_TITLE, MACRO_NOTE)
