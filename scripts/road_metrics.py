"""Rule road_metrics: along-track and radial PSDs, ISO 8608 class and IRI of one road grid."""

import json

from roadtex.logs import log_to
from roadtex.surface.grid import load_npz
from roadtex.surface.metrics import road_metrics

with log_to(snakemake.log[0]) as log:
    grid = load_npz(snakemake.input[0])
    psd, psd2d, metrics = road_metrics(grid, snakemake.params.psd, snakemake.params.iri)
    log.info("ISO 8608 class %s, Gd(n0) %s m^3, IRI %s m/km %s", metrics["iso_class"], metrics["gd0_m3"],
             metrics["iri_mean_m_per_km"], metrics["iso_note"])
    psd.to_parquet(snakemake.output.psd, index=False)
    psd2d.to_parquet(snakemake.output.psd2d, index=False)
    with open(snakemake.output.metrics, "w") as fh:
        json.dump(metrics, fh, indent=2, sort_keys=True)
