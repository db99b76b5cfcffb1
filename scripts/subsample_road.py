"""Rule subsample_road: subsample the measured grid to one coarser resolution."""

from roadtex.logs import log_to
from roadtex.surface.grid import load_npz, save_npz
from roadtex.surface.subsample import subsample

with log_to(snakemake.log[0]) as log:
    grid = load_npz(snakemake.input[0])
    target_m = float(snakemake.wildcards.res) * 1e-3
    out = subsample(grid, target_m, snakemake.params.method, snakemake.params.min_valid_fraction)
    log.info("%s -> %s by %s", grid.shape, out.shape, snakemake.params.method)
    save_npz(out, snakemake.output[0])
