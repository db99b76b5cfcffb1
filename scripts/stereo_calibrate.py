"""Rule stereo_calibrate: calibrate each camera and the pair from the campaign's calibration views."""

from pathlib import Path

from roadtex.campaign.manifest import load_campaign
from roadtex.logs import log_to
from roadtex.stereo.calibration import calibrate_campaign

with log_to(snakemake.log[0]) as log:
    # Only the files this rule declares need exist; the whole campaign was checked at start.
    campaign = load_campaign(Path(snakemake.input.manifest).parent, check_files=False)
    calib = calibrate_campaign(campaign, snakemake.input.pairs, snakemake.params.calibration)
    log.info("stereo RMS %.3f px over %d views (%d skipped), baseline %.5f m", calib.rms_stereo_px,
             len(calib.used_views), len(calib.skipped_views), calib.baseline_m)
    calib.to_json(snakemake.output[0])
