"""Rule import_road: read a section's road measurement from the campaign into a roadtex NPZ grid."""

from pathlib import Path

from roadtex.campaign.manifest import load_campaign
from roadtex.logs import log_to
from roadtex.surface.grid import save_npz
from roadtex.surface.road_import import import_road, import_stereo_road

with log_to(snakemake.log[0]) as log:
    # Only the files this rule declares need exist; the whole campaign was checked at start.
    campaign = load_campaign(Path(snakemake.input.manifest).parent, check_files=False)
    section = snakemake.wildcards.section
    if snakemake.params.source == "stereo":
        grid = import_stereo_road(campaign, section, snakemake.input.road)
    else:
        grid = import_road(campaign, section)
    log.info("%s: %s grid, dx %.4g m, dy %.4g m, %.3f %% missing", grid.meta["source"], grid.shape,
             grid.dx, grid.dy, 100 * grid.missing_fraction)
    save_npz(grid, snakemake.output[0])
