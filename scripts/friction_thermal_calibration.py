"""Rule friction_thermal_calibration: quadratic fit of reference temperature against raw counts."""

import json
from pathlib import Path

from roadtex.campaign.manifest import load_campaign
from roadtex.friction.campaign_inputs import calibration_series
from roadtex.friction.thermal import fit_calibration
from roadtex.logs import log_to

with log_to(snakemake.log[0]) as log:
    campaign = load_campaign(Path(snakemake.input.manifest).parent, check_files=False)
    points, meta = calibration_series(campaign)
    fit = fit_calibration(points["counts_mean"], points["reference_T_C"])
    points["fitted_T_C"] = fit.temperature_C(points["counts_mean"].to_numpy())
    points["residual_K"] = points["fitted_T_C"] - points["reference_T_C"]
    log.info("%d points, counts %.0f-%.0f, rms residual %.3f K (reference accuracy +-%s C)", len(points),
             fit.count_min, fit.count_max, fit.rms_C, meta.get("reference_accuracy_C"))
    points.to_csv(snakemake.output.points, index=False)
    # Only the fit's own fields: CalibrationFit.from_dict reads the file back strictly.
    Path(snakemake.output.fit).write_text(json.dumps(fit.to_dict(), indent=2, sort_keys=True))
