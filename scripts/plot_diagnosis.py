"""Rule plot_diagnosis: the macro diagnosis's evidence figure (docs/diagnosis.md)."""

from roadtex.diagnosis.macro import read_report
from roadtex.logs import log_to
from roadtex.report.diagnosis_figures import macro_figure
from roadtex.tables.vehicle_tables import load_run, run_folders

with log_to(snakemake.log[0]) as log:
    inp = snakemake.input
    measured = [load_run(s, m) for s, m in run_folders(inp.measured)]
    path = macro_figure(read_report(inp.report), measured, load_run(*inp.baseline), load_run(*inp.extended),
                        snakemake.params.comparison, snakemake.output[0])
    log.info("%s written", path)
