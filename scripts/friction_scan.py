"""Rule friction_scan: a laser scan read, levelled and its short dropouts bridged (docs/friction.md)."""

import json
from pathlib import Path

from roadtex.campaign.manifest import load_campaign
from roadtex.friction.scan import fill_holes, level, read_scan, write_scan
from roadtex.logs import log_to

with log_to(snakemake.log[0]) as log:
    campaign = load_campaign(Path(snakemake.input.manifest).parent, check_files=False)
    m = campaign.micro_scans(snakemake.wildcards.surface)[0]
    dy_mm = m.dy_mm if m.dy_mm is not None else m.dx_mm
    raw = read_scan(m.path, expected_step_m=(float(m.dx_mm) * 1e-3, float(dy_mm) * 1e-3))
    levelled, slope_x, slope_y = level(raw)
    filled, filled_fraction = fill_holes(levelled, int(snakemake.params.scan["fill_max_gap_points"]))
    record = {"measurement": m.id, "source": str(m.path), "shape": list(raw.shape), "dx_m": raw.dx_m,
              "dy_m": raw.dy_m, "x0_m": raw.x0_m, "y0_m": raw.y0_m, "valid_fraction_raw": raw.valid_fraction,
              "slope_x": slope_x, "slope_y": slope_y, "filled_fraction": filled_fraction,
              "valid_fraction": filled.valid_fraction}
    log.info("%s: %s points at %.4g mm, %.2f %% valid, %.3f %% filled", m.id, raw.shape, raw.dx_m * 1e3,
             100 * raw.valid_fraction, 100 * filled_fraction)
    write_scan(snakemake.output.scan, filled, {"step": "level_and_fill", **record})
    Path(snakemake.output.meta).write_text(json.dumps(record, indent=2, sort_keys=True))
