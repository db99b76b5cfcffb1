"""Rule friction_estimate: Klueppel and Persson friction along a drag line, with both rubber models."""

import json
import warnings
from pathlib import Path

import pandas as pd

from roadtex.friction.estimate import WindowSpectra, estimate_from_spectra
from roadtex.friction.rubber_fit import RUBBER_MODELS, rubber_for_speed
from roadtex.friction.study import estimate_conditions, estimate_params
from roadtex.logs import log_to

with log_to(snakemake.log[0]) as log:
    w, p = snakemake.wildcards, snakemake.params
    spectra = WindowSpectra.load(snakemake.input.spectra)
    record = json.loads(Path(snakemake.input.rubber).read_text())
    cond = estimate_conditions(pd.read_csv(snakemake.input.runs), pd.read_csv(snakemake.input.temperatures),
                               pd.read_csv(snakemake.input.areas), w.surface, float(w.d), float(w.v),
                               p.temperature_source, p.rubber["reference_temperature_C"])
    frame, meta = None, {"conditions": cond, "models": {}}
    for model in RUBBER_MODELS:
        name, rubber_params = rubber_for_speed(record, model, float(w.v))
        params = estimate_params(spectra, p.estimate, p.rubber, name, rubber_params)
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            est = estimate_from_spectra(spectra, cond["speed_m_s"], cond["sigma0_Pa"], cond["temperature_C"],
                                        None, params)
        for c in caught:
            log.warning("%s: %s", model, c.message)
        renamed = est.rename(columns={"mu_klueppel": f"mu_klueppel_{model}", "mu_persson": f"mu_persson_{model}",
                                      "z_p_m": f"z_p_{model}_m"})
        frame = renamed if frame is None else frame.merge(
            renamed[["x_m", f"mu_klueppel_{model}", f"mu_persson_{model}", f"z_p_{model}_m"]], on="x_m")
        meta["models"][model] = {k: est.attrs[k] for k in ("nan_reasons", "flat_windows", "n_windows", "wlf",
                                                           "modulus_evaluations")}
        meta["models"][model]["rubber_params"] = rubber_params
        log.info("%s: mu klueppel %.3f, persson %.3f (means), NaN reasons %s", model,
                 est["mu_klueppel"].mean(), est["mu_persson"].mean(), est.attrs["nan_reasons"])
    meta.update(dx_m=spectra.dx_m, spectra_params=spectra.params, surface=w.surface,
                displacement_mm=float(w.d), speed_m_min=float(w.v), resolution_mm=float(w.res))
    frame.to_parquet(snakemake.output.estimate, index=False)
    Path(snakemake.output.meta).write_text(json.dumps(meta, indent=2, sort_keys=True, default=str))
