"""Rule stereo_flatness: the rig's disparity bias from the image pairs of the flat reference plate."""

from pathlib import Path

import cv2

from roadtex.campaign.manifest import load_campaign
from roadtex.logs import log_to
from roadtex.stereo.flatness import campaign_bias

with log_to(snakemake.log[0]) as log:
    cv2.setNumThreads(snakemake.threads)
    campaign = load_campaign(Path(snakemake.input.manifest).parent, check_files=False)
    bias = campaign_bias(campaign, snakemake.input.calibration, snakemake.params.stereo)
    r = bias.report
    log.info("disparity bias %.4f px peak to valley (%.1f um of depth at %.3f m); plate flatness %.4f px",
             r["bias_peak_to_valley_px"], r["bias_peak_to_valley_depth_um"], r["plate_depth_m"],
             r["flatness_limit_px"])
    bias.to_json(snakemake.output[0])
