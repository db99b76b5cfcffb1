"""Rule plot_friction: the friction stage's figures (docs/friction.md)."""

from pathlib import Path

from roadtex.logs import log_to
from roadtex.report.friction_figures import friction_figures

with log_to(snakemake.log[0]) as log:
    outputs = {Path(f).stem: f for f in snakemake.output}
    written = friction_figures(snakemake.input, outputs, snakemake.params.surfaces, snakemake.params.tables)
    log.info("%d figures", len(written))
