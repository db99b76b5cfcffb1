"""Rule export_crg: write one road grid as OpenCRG (straight reference line, explicit empty modifiers)."""

from roadtex.logs import log_to
from roadtex.surface.crg import write_crg
from roadtex.surface.grid import load_npz

with log_to(snakemake.log[0]) as log:
    grid = load_npz(snakemake.input[0])
    info = write_crg(grid, snakemake.output[0], fill_holes=snakemake.params.fill_holes, comments=[
        f"roadtex road {grid.meta.get('section', '')} at {snakemake.wildcards.res} mm",
        f"source: {grid.meta.get('source', '')}",
        f"subsampling: {grid.meta.get('subsample_method', 'none (measured grid)')}",
    ])
    log.info("wrote %s, %d holes filled", snakemake.output[0], info["filled_cells"])
