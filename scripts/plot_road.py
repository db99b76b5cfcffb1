"""Rule plot_road: height map, a profile and the PSD with ISO 8608 class bands for one road."""

import json

import pandas as pd

from roadtex.logs import log_to
from roadtex.report.road_figure import plot_road
from roadtex.surface.grid import load_npz

with log_to(snakemake.log[0]):
    grid = load_npz(snakemake.input.grid)
    psd = pd.read_parquet(snakemake.input.psd)
    with open(snakemake.input.metrics) as fh:
        metrics = json.load(fh)
    plot_road(grid, psd, metrics, snakemake.output[0])
