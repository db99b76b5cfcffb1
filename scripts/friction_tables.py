"""Rule friction_tables: Tables 6-9 (Eq. 22), the estimator/rubber comparison and the estimate conditions."""

from pathlib import Path

import pandas as pd

from roadtex.friction.study import estimate_column, friction_tables, load_estimates, model_comparison, study_layout
from roadtex.logs import log_to
from roadtex.tables.friction_tables import write_friction_table
from roadtex.tables.markdown import write_table

with log_to(snakemake.log[0]) as log:
    p = snakemake.params
    estimates, conditions = load_estimates(snakemake.input.estimates)
    experiments = {s: (pd.read_parquet(pos), pd.read_parquet(tr))
                   for s, pos, tr in zip(p.surfaces, snakemake.input.positions, snakemake.input.trends)}
    layout = study_layout(estimates, p.tables["resolution_displacement_mm"])
    column = estimate_column(p.tables["estimator"], p.tables["rubber_model"])
    out = Path(snakemake.output.models_csv).parent
    tables = friction_tables(estimates, experiments, layout, column)
    missing = [n for n in p.names if n not in tables]
    if missing:
        raise ValueError(f"tables {missing} could not be built: their displacement "
                         f"{layout['resolution_displacement_mm']} mm has no drag runs")
    for name in p.names:
        df, title = tables[name]
        write_friction_table(df, out / f"{name}.csv", out / f"{name}.md", title,
                             f"Estimator column {column} (config friction.tables).")
        log.info("%s: %d rows", name, len(df))
    columns = sorted(c for c in next(iter(estimates.values())).columns if c.startswith("mu_"))
    models = model_comparison(estimates, experiments, layout, columns)
    write_table(models, snakemake.output.models_csv, snakemake.output.models_md,
                "Friction estimators and rubber models: Eq. 22 error over the speeds",
                "Mean, min and max over the speeds of the Table 6/8 estimation error of each estimate column "
                "(mu_<estimator>_<rubber>) at the scan's own resolution; the experimental column is the "
                "experiment's error against the same reference.")
    write_table(conditions, snakemake.output.conditions_csv, snakemake.output.conditions_md,
                "Friction estimates: measured conditions and mean mu",
                "fz_N is the mean normal force in steady sliding over the repeats, sigma0_Pa = fz_N / "
                "contact_area_m2 (imprint), temperature_C the block's mean in the thermal frame after the run "
                "(config friction.temperature_source); log10_aT the WLF shift from the rubber's reference "
                "temperature.")
    log.info("%d estimates, %d model rows", len(conditions), len(models))
