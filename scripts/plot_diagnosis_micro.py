"""Rule plot_diagnosis_micro: the micro diagnosis's evidence figure (docs/diagnosis.md)."""

from roadtex.diagnosis.micro import read_micro_extended, read_micro_report
from roadtex.logs import log_to
from roadtex.report.diagnosis_figures import micro_figure

with log_to(snakemake.log[0]) as log:
    inp = snakemake.input
    path = micro_figure(read_micro_report(inp.report), read_micro_extended(inp.extended), snakemake.output[0])
    log.info("%s written", path)
