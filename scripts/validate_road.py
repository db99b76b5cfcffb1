"""Rule validate_road (validation only): compare the measured road grid with the generated campaign's truth."""

import json

from roadtex.logs import log_to
from roadtex.surface.grid import load_npz
from roadtex.validation.road import compare_road

with log_to(snakemake.log[0]) as log:
    result = compare_road(load_npz(snakemake.input.grid), load_npz(snakemake.input.truth))
    log.info("rms error %.4g mm over %d nodes", result["rms_error_mm"], result["n_compared"])
    with open(snakemake.output[0], "w") as fh:
        json.dump(result, fh, indent=2, sort_keys=True)
