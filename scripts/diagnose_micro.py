"""Rule diagnose_micro: named causes of the drag tests' friction against the estimate (docs/diagnosis.md)."""

import json
from pathlib import Path

import pandas as pd

from roadtex.atomic import write_atomic
from roadtex.diagnosis.macro import report_json
from roadtex.diagnosis.micro import run_micro_diagnosis
from roadtex.diagnosis.micro_records import micro_records, shift_nodes
from roadtex.friction.estimate import WindowSpectra
from roadtex.friction.study import load_estimates
from roadtex.logs import log_to
from roadtex.tables.diagnosis_tables import MICRO_NOTE, MICRO_TITLE, micro_table
from roadtex.tables.markdown import write_table

with log_to(snakemake.log[0]) as log:
    p, inp = snakemake.params, snakemake.input
    estimates, _ = load_estimates(inp.estimates)
    spectra = {s: WindowSpectra.load(f) for s, f in zip(p.surfaces, inp.spectra)}
    positions = {s: pd.read_parquet(f) for s, f in zip(p.surfaces, inp.positions)}
    records = micro_records(estimates, spectra, positions, pd.read_csv(inp.temperatures),
                            json.loads(Path(inp.rubber).read_text()), p.friction, p.model, shift_nodes(p.micro),
                            fine_cfg=p.micro, areas=pd.read_csv(inp.areas), areas_path=inp.areas,
                            temperatures_path=inp.temperatures, progress=log.info)
    report, extended = run_micro_diagnosis(records, p.micro, p.model, z=p.z, min_gain_pct=p.min_gain_pct,
                                           max_causes=p.max_causes)
    log.info("held out: %.2f %% -> %.2f %%; accepted %s", report["error_before_pct"], report["error_after_pct"],
             [v["name"] for v in report["accepted"]])
    text = report_json(report)
    write_atomic(snakemake.output.report, lambda fh: fh.write(text), binary=False)
    write_atomic(snakemake.output.extended, lambda fh: extended.to_parquet(fh, index=False))
    write_table(micro_table(report), snakemake.output.csv, snakemake.output.md, MICRO_TITLE, MICRO_NOTE)
