"""Rule stereo_clouds: rectify, correlate and triangulate every image pair of one section."""

from pathlib import Path

import cv2

from roadtex.campaign.manifest import load_campaign
from roadtex.logs import log_to
from roadtex.stereo.reconstruct import save_clouds, section_clouds

with log_to(snakemake.log[0]) as log:
    cv2.setNumThreads(snakemake.threads)
    # Only the files this rule declares need exist; the whole campaign was checked at start.
    campaign = load_campaign(Path(snakemake.input.manifest).parent, check_files=False)
    clouds = section_clouds(campaign, snakemake.wildcards.section, snakemake.input.calibration,
                            snakemake.params.stereo, snakemake.input.get("bias"))
    log.info("%d pairs correlated", len(clouds))
    save_clouds(clouds, snakemake.output[0])
