"""Rule plot_diagnosis_micro: the micro diagnosis's evidence figure (docs/diagnosis.md)."""

from roadtex.diagnosis.micro import read_micro_extended, read_micro_report
from roadtex.logs import log_to
from roadtex.report.diagnosis_figures import causes_figure, micro_figure

with log_to(snakemake.log[0]) as log:
    inp = snakemake.input
    report = read_micro_report(inp.report)
    path = micro_figure(report, read_micro_extended(inp.extended), snakemake.output[0])
    log.info("%s written", path)
    causes = [("", v) for v in report["accepted"]]
    path = causes_figure(causes, snakemake.output[1], "Micro diagnosis: each accepted cause and what it explains")
    log.info("%s written (%d causes)", path, len(causes))
