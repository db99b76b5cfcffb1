"""Rule generate_campaign: write the virtual test site's campaign (manifest, raw files, truth/)."""

from pathlib import Path

from roadtex.logs import log_to
from roadtex.site.generate import generate_campaign

with log_to(snakemake.log[0]) as log:
    out = Path(snakemake.output[0]).parent
    log.info("generating the virtual test site into %s (seed %s)", out, snakemake.params.campaign["seed"])
    generate_campaign(snakemake.params.campaign, out)
    log.info("wrote %d files", len(snakemake.output))
