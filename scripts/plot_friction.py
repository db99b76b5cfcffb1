"""Rule plot_friction: the friction stage's figures (docs/friction.md)."""

import json
import math
from pathlib import Path

import numpy as np
import pandas as pd

from roadtex.friction.scan import read_scan
from roadtex.friction.study import estimate_column, load_estimates
from roadtex.logs import log_to
from roadtex.report import friction_figures as ff

with log_to(snakemake.log[0]) as log:
    p, inp = snakemake.params, snakemake.input
    out = {Path(f).stem: f for f in snakemake.output}
    ff.thermal_calibration_figure(pd.read_csv(inp.points), json.loads(Path(inp.fit).read_text()),
                                  out["thermal_calibration"])
    ff.temperature_rise_figure(pd.read_csv(inp.temperatures), out["temperature_rise"])
    estimates, conditions = load_estimates(inp.estimates)
    record = json.loads(Path(inp.rubber).read_text())
    # The Klueppel band of the study: 2 pi v / block length to 2 pi v / (lambda_min_steps * finest step).
    spectra_params = json.loads(Path(inp.estimates[1]).read_text())["spectra_params"]
    dx = min(k[3] for k in estimates) * 1e-3
    v_lo, v_hi = conditions["speed_m_min"].min() / 60, conditions["speed_m_min"].max() / 60
    band = (2 * math.pi * v_lo / spectra_params["block_length_m"],
            2 * math.pi * v_hi / (spectra_params["lambda_min_steps"] * dx))
    ff.rubber_figure(pd.read_csv(inp.damping), record, band, out["rubber"])
    face = spectra_params["block_length_m"] * spectra_params["block_width_m"]
    ff.contact_area_figure(pd.read_csv(inp.areas), face, out["contact_area"])
    ff.resolution_figure({Path(t).stem: pd.read_csv(t) for t in inp.tables if "resolution" in Path(t).stem},
                         out["resolution"])
    column = estimate_column(p.tables["estimator"], p.tables["rubber_model"])
    for s, scan_path, pos, tr in zip(p.surfaces, inp.scans, inp.positions, inp.trends):
        native = min(k[3] for k in estimates if k[0] == s)
        est = {(k[1], k[2]): df for k, df in estimates.items() if k[0] == s and k[3] == native}
        scan = read_scan(scan_path)
        y = json.loads(Path([f for f in inp.estimates if f"/{s}/" in f and f.endswith(".json")][0]).read_text())[
            "spectra_params"]["y_centre_m"]
        j = int(np.clip(round((y - scan.y0_m) / scan.dy_m), 0, scan.shape[1] - 1))
        ff.traces_figure(s, pd.read_parquet(pos), pd.read_parquet(tr), est, column, scan.x_m, scan.z_m[:, j],
                         out[f"traces_{s}"])
    log.info("%d figures", len(snakemake.output))
