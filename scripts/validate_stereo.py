"""Rule validate_stereo (validation only): the stereo measurement of one section against the truth."""

import json

import numpy as np
import pandas as pd

from roadtex.logs import log_to
from roadtex.site.sections import STONE
from roadtex.stereo.calibration import StereoCalibration
from roadtex.surface.grid import load_npz
from roadtex.validation.stereo import validate_section

with log_to(snakemake.log[0]) as log:
    i = snakemake.input
    result = validate_section(
        StereoCalibration.from_json(i.calibration), json.loads(open(i.rig).read()), load_npz(i.grid),
        pd.read_csv(i.poses), load_npz(i.truth), np.load(i.labels), pd.read_csv(i.true_poses), STONE)
    log.info("stone rms %.3f mm over %.1f %% of the stone area; drift %.2f mm", result["stone_rms_error_mm"],
             100 * result["stone_coverage"], result["drift_end_mm"])
    with open(snakemake.output[0], "w") as fh:
        json.dump({"section": snakemake.wildcards.section, **result}, fh, indent=2, sort_keys=True)
