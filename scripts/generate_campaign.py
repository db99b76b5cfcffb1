"""Rules generate_*: write one part of the virtual test site's campaign (manifest, raw files, truth/)."""

from pathlib import Path

from roadtex.logs import log_to
from roadtex.site.generate import generate_part

with log_to(snakemake.log[0]) as log:
    part = snakemake.params.part
    out = Path(snakemake.params.out_dir)
    log.info("generating part %s of the virtual test site into %s (seed %s)", part, out,
             snakemake.params.campaign["seed"])
    generate_part(snakemake.params.campaign, out, part, progress=log.info)
    log.info("done")
