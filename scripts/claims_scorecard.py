"""Rule claims_scorecard: the thesis's quantitative conclusions against this study's tables."""

from pathlib import Path

import pandas as pd

from roadtex.logs import log_to
from roadtex.tables.claims import CLAIMS_NOTE, CLAIMS_TITLE, read_thesis_tables, scorecard
from roadtex.tables.markdown import write_table

with log_to(snakemake.log[0]) as log:
    ours = {Path(p).stem: pd.read_csv(p) for p in snakemake.input.ours}
    thesis, message = read_thesis_tables(snakemake.params.thesis_dir)
    log.info(message)
    card = scorecard(ours, thesis)
    write_table(card, snakemake.output.csv, snakemake.output.md, CLAIMS_TITLE, CLAIMS_NOTE)
    log.info("%d claims: %d hold, %d do not, %d not available", len(card), int(card["agree"].eq(True).sum()),
             int(card["agree"].eq(False).sum()), int(card["agree"].isna().sum()))
