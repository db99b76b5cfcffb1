"""Rule plot_diagnosis: the macro diagnosis's evidence figure (docs/diagnosis.md)."""

from roadtex.diagnosis.macro import read_report
from roadtex.logs import log_to
from roadtex.report.diagnosis_figures import causes_figure, macro_figure
from roadtex.tables.vehicle_tables import load_run, run_folders

with log_to(snakemake.log[0]) as log:
    inp = snakemake.input
    measured = [load_run(s, m) for s, m in run_folders(inp.measured)]
    report = read_report(inp.report)
    path = macro_figure(report, measured, load_run(*inp.baseline), load_run(*inp.extended),
                        snakemake.params.comparison, snakemake.output[0])
    log.info("%s written", path)
    # the profile channel first: its causes are fitted there and carried to the others
    order = sorted(report["channels"], key=lambda c: c != report.get("profile_channel"))
    causes = [(c, v) for c in order for v in report["channels"][c]["accepted"]]
    path = causes_figure(causes, snakemake.output[1], "Macro diagnosis: each accepted cause and what it explains")
    log.info("%s written (%d causes)", path, len(causes))
