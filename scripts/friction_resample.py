"""Rule friction_resample: a processed scan resampled to another step (Tables 7 and 9)."""

from roadtex.friction.scan import read_scan, resample, write_scan
from roadtex.logs import log_to

with log_to(snakemake.log[0]) as log:
    scan = read_scan(snakemake.input.scan)
    out = resample(scan, float(snakemake.params.step_m), int(snakemake.params.order))
    log.info("%s -> %s points at %.4g mm", scan.shape, out.shape, out.dx_m * 1e3)
    write_scan(snakemake.output.scan, out, {"step": "resample", "step_m": out.dx_m,
                                            "order": int(snakemake.params.order)})
