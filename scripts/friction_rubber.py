"""Rule friction_rubber: loop damping per speed, the thesis's Zener and the broad Prony fit."""

import json
from pathlib import Path

import pandas as pd

from roadtex.campaign.manifest import load_campaign
from roadtex.friction.campaign_inputs import hysteresis_logs, hysteresis_test
from roadtex.friction.rubber_fit import (
    RubberFitParams,
    contact_area_at,
    damping_table,
    fit_rubber,
)
from roadtex.friction.study import ESTIMATE_RUBBER_KEYS
from roadtex.logs import log_to

with log_to(snakemake.log[0]) as log:
    campaign = load_campaign(Path(snakemake.input.manifest).parent, check_files=False)
    test = hysteresis_test(campaign)
    area = contact_area_at(pd.read_csv(snakemake.input.areas), test["compression_m"] * 1e3)
    params = RubberFitParams.from_config({k: v for k, v in snakemake.params.rubber.items()
                                          if k not in ESTIMATE_RUBBER_KEYS})
    damping = damping_table(hysteresis_logs(campaign), test["thickness_m"], test["compression_m"], area, params)
    record = fit_rubber(damping, test["amplitude_m"], test["thickness_m"], test["compression_m"], area,
                        test["motion"], params)
    p = record["prony"]
    log.info("damping %.0f-%.0f N s/m over %d speeds; Prony log10 tau_min %.2f, %.1f decades, F_f %.1f +- %.1f N, "
             "rms ln residual %.3f, at bounds %s", damping["damping_N_s_per_m"].min(),
             damping["damping_N_s_per_m"].max(), len(damping), p["log10_tau_min_s"], p["decades"],
             p["friction_force_N"], p["friction_force_N_se"], p["rms_log_residual"], p["at_bounds"])
    damping.to_csv(snakemake.output.damping, index=False)
    Path(snakemake.output.rubber).write_text(json.dumps(record, indent=2, sort_keys=True))
