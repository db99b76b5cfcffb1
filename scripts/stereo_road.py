"""Rule stereo_road: register a section's clouds, interpolate the 1 mm road grid, model the ramps."""

import json
from pathlib import Path

from roadtex.campaign.manifest import load_campaign
from roadtex.logs import log_to
from roadtex.stereo.reconstruct import load_clouds, section_road
from roadtex.surface.grid import save_npz

with log_to(snakemake.log[0]) as log:
    # Only the files this rule declares need exist; the whole campaign was checked at start.
    campaign = load_campaign(Path(snakemake.input.manifest).parent, check_files=False)
    grid, poses, report, registration = section_road(
        campaign, snakemake.wildcards.section, load_clouds(snakemake.input.clouds), snakemake.input.calibration,
        snakemake.params.stereo, snakemake.params.seed)
    log.info("grid %s, %.2f %% holes, %.2f %% modelled", grid.shape, 100 * grid.missing_fraction,
             100 * grid.modelled_fraction)
    save_npz(grid, snakemake.output.grid)
    poses.to_csv(snakemake.output.poses, index=False, float_format="%.9g")
    with open(snakemake.output.report, "w") as fh:
        json.dump({**report, "registration": registration}, fh, indent=2, sort_keys=True)
