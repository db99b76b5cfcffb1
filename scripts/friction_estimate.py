"""Rule friction_estimate: Klueppel and Persson friction along a drag line, with both rubber models."""

import json
from pathlib import Path

import pandas as pd

from roadtex.friction.estimate import WindowSpectra
from roadtex.friction.study import estimate_all_models, estimate_conditions
from roadtex.logs import log_to

with log_to(snakemake.log[0]) as log:
    w, p = snakemake.wildcards, snakemake.params
    spectra = WindowSpectra.load(snakemake.input.spectra)
    record = json.loads(Path(snakemake.input.rubber).read_text())
    cond = estimate_conditions(pd.read_csv(snakemake.input.runs), pd.read_csv(snakemake.input.temperatures),
                               pd.read_csv(snakemake.input.areas), w.surface, float(w.d), float(w.v),
                               p.temperature_source, p.rubber["reference_temperature_C"])
    frame, models, messages = estimate_all_models(spectra, record, cond, p.estimate, p.rubber, float(w.v))
    for m in messages:
        log.warning("%s", m)
    for col in (c for c in frame.columns if c.startswith("mu_")):
        log.info("%s: mean %.4f, %d NaN of %d", col, frame[col].mean(), int(frame[col].isna().sum()), len(frame))
    meta = {"conditions": cond, "models": models, "dx_m": spectra.dx_m, "spectra_params": spectra.params,
            "surface": w.surface, "displacement_mm": float(w.d), "speed_m_min": float(w.v),
            "resolution_mm": float(w.res)}
    frame.to_parquet(snakemake.output.estimate, index=False)
    Path(snakemake.output.meta).write_text(json.dumps(meta, indent=2, sort_keys=True, default=str))
