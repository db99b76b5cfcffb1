"""Rule friction_temperatures: the tread block's mean temperature before and after every drag run."""

import json
import warnings
from pathlib import Path

from roadtex.campaign.manifest import load_campaign
from roadtex.friction.campaign_inputs import run_temperatures
from roadtex.friction.thermal import CalibrationExtrapolationWarning, CalibrationFit
from roadtex.logs import log_to

with log_to(snakemake.log[0]) as log:
    campaign = load_campaign(Path(snakemake.input.manifest).parent, check_files=False)
    fit = CalibrationFit.from_dict(json.loads(Path(snakemake.input.fit).read_text()), snakemake.input.fit)
    # Extrapolated frames are flagged per run in the table instead of warning per frame.
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", CalibrationExtrapolationWarning)
        table = run_temperatures(campaign, fit)
    log.info("%d runs; rise %.2f-%.2f K; %d with counts outside the calibration", len(table),
             table["rise_K"].min(), table["rise_K"].max(), int(table["extrapolated"].sum()))
    table.to_csv(snakemake.output[0], index=False)
