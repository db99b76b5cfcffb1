"""Rule import_road: read a section's road measurement from the campaign into a roadtex NPZ grid."""

from pathlib import Path

from roadtex.campaign.manifest import load_campaign
from roadtex.logs import log_to
from roadtex.surface.grid import save_npz
from roadtex.surface.road_import import import_road

with log_to(snakemake.log[0]) as log:
    campaign = load_campaign(Path(snakemake.input.manifest).parent)
    grid = import_road(campaign, snakemake.wildcards.section)
    log.info("%s: %s grid, dx %.4g m, dy %.4g m, %.3f %% missing", grid.meta["source"], grid.shape,
             grid.dx, grid.dy, 100 * grid.missing_fraction)
    save_npz(grid, snakemake.output[0])
